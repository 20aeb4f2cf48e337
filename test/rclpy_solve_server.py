"""A pure-rclpy pmf_msgs/Solve server (Fast DDS through rclpy's defaults):
the baseline the lossy-link tests compare the node with. It answers every
request at once with code OK and no solution, so what is measured is the
transport. Usage: python rclpy_solve_server.py SERVICE_NAME"""
import sys

import rclpy
from pmf_msgs.srv import Solve
from rclpy.node import Node


def main():
    rclpy.init()
    node = Node("rclpy_solve_baseline")

    def answer(request, response):
        response.code = Solve.Response.OK
        response.message = "baseline"
        return response

    node.create_service(Solve, sys.argv[1], answer)
    print("serving", flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
