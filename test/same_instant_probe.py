"""One start as a launch file makes it: an rclpy participant, then at once
two pmf nodes (/l/pmf and /r/pmf, started by this process and stopped by
PID); waits up to 15 s until both solve services are available and both
nodes are in the graph, and prints one JSON line: seconds until each
service was found, and the nodes listed. Run by test_ros_cli.py, in its
private network namespace."""
import json
import subprocess
import sys
import time

import rclpy
from pmf_msgs.srv import Solve
from rclpy.node import Node


def main(binary, params_path, log_stem):
    rclpy.init()
    node = Node("same_instant_probe")
    procs = [subprocess.Popen([binary, "--ros-args", "-r", "__node:=pmf", "-r", f"__ns:=/{ns}",
                               "--params-file", params_path],
                              stdout=open(f"{log_stem}_{ns}.log", "w"), stderr=subprocess.STDOUT)
             for ns in ("l", "r")]
    t0 = time.monotonic()
    clients = {ns: node.create_client(Solve, f"/{ns}/pmf/solve") for ns in ("l", "r")}
    found, listed = {}, []
    try:
        while time.monotonic() - t0 < 15.0 and (len(found) < 2 or len(listed) < 2):
            for ns, c in clients.items():
                if ns not in found and c.service_is_ready():
                    found[ns] = round(time.monotonic() - t0, 2)
            listed = sorted(ns for name, ns in node.get_node_names_and_namespaces() if name == "pmf")
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        for p in procs:
            p.terminate()
        codes = [p.wait(timeout=10) for p in procs]
    print(json.dumps({"found": found, "listed": listed, "exit": codes}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(*sys.argv[1:4])
