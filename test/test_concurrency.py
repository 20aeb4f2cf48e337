"""Replies under concurrent load: 8 client processes, each a new client
whose first call counts, call `solve` 150 times each at once (1 200
calls, while the later processes are still starting and the earlier ones
are already calling). No reply may be lost: each waits 5 s, once.

Before replies went to the requesting client's reader alone, 1 to 8 of
1 600 such calls were lost: every reply went to every client's reader,
and a client slowed by the others (two cores, eight Python processes)
found its own reply pushed out of its KeepLast(10) history.

The figure in docs/reliability.md is the same test scaled up, with an rclpy server
answering the same load in the same run as the baseline:
    PMF_LOAD_ROUNDS=7 PMF_LOAD_CALLS=200 PMF_LOAD_BASELINE=1 \\
        launch_scripts/netns.sh bash -c '. launch_scripts/env.sh && \\
        python -m pytest -q -s -p no:cacheprovider test/test_concurrency.py'
"""
import os
import subprocess
import sys
import time

from pmf_helpers import ROOT, abrupt_env

LOAD_CLIENT = """
import os, sys, rclpy
sys.path.insert(0, 'test')
from pmf_helpers import load_yaml, task_msg
from pmf_msgs.srv import Solve
rclpy.init()
n = rclpy.create_node('load_%d' % os.getpid())
c = n.create_client(Solve, sys.argv[2])
assert c.wait_for_service(timeout_sec=60)
req = Solve.Request(task=task_msg(load_yaml('painting.yaml')))
lost = 0
for i in range(int(sys.argv[1])):
    f = c.call_async(req)
    rclpy.spin_until_future_complete(n, f, timeout_sec=5.0)
    if not f.done() or f.result().code != Solve.Response.OK:
        lost += 1
        c.remove_pending_request(f)
print('lost', lost, flush=True)
# Without rclpy's teardown: Fast DDS's delete_participant can spin for good
# on an in-flight discovery callback (one CI run's client, its 150 replies
# all in, spun at 100 % for 15 minutes in DomainParticipant::set_listener;
# eProsima/Fast-DDS#6513). The node sees the client vanish, as others do.
os._exit(0)
"""

# The baseline: an rclpy (Fast DDS) server answering every request at once.
BASELINE_SERVER = """
import rclpy
from pmf_msgs.srv import Solve
rclpy.init()
n = rclpy.create_node('pmf_baseline')
def answer(req, resp):
    resp.code = Solve.Response.OK
    return resp
s = n.create_service(Solve, '/pmf_baseline/solve', answer)
rclpy.spin(n)
"""


def load(service, clients, calls, rounds):
    """Lost replies over `rounds` rounds of `clients` new client processes
    calling `service` `calls` times each, and the wall time."""
    lost, t0 = 0, time.monotonic()
    for _ in range(rounds):
        procs = [subprocess.Popen([sys.executable, "-c", LOAD_CLIENT, str(calls), service], cwd=ROOT,
                                  stdout=subprocess.PIPE, text=True, env=abrupt_env()) for _ in range(clients)]
        for p in procs:
            out, _ = p.communicate(timeout=900)
            assert p.returncode == 0, out
            lost += int(out.split()[-1])
    return lost, time.monotonic() - t0


def test_no_reply_is_lost_under_concurrent_load(pmf_node):
    clients = 8
    calls = int(os.environ.get("PMF_LOAD_CALLS", "150"))
    rounds = int(os.environ.get("PMF_LOAD_ROUNDS", "1"))
    total = clients * calls * rounds
    lost, elapsed = load("/pmf_node/solve", clients, calls, rounds)
    print(f"pmf_node: {lost} of {total} replies lost ({clients} clients x {calls} calls x {rounds} rounds, {elapsed:.0f} s)")
    if os.environ.get("PMF_LOAD_BASELINE") == "1":
        server = subprocess.Popen([sys.executable, "-c", BASELINE_SERVER], cwd=ROOT)
        try:
            time.sleep(2.0)
            base_lost, base_elapsed = load("/pmf_baseline/solve", clients, calls, rounds)
            print(f"rclpy server (baseline): {base_lost} of {total} replies lost ({base_elapsed:.0f} s)")
        finally:
            server.terminate()
            server.wait(timeout=10)
    assert lost == 0, f"{lost} of {total} replies lost"
    assert pmf_node.alive()
