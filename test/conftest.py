import os
import sys
import time

import pytest
import rclpy
from rclpy.node import Node

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pmf_helpers import NodeProcess  # noqa: E402


def pytest_sessionstart(session):
    if os.environ.get("PMF_IN_NETNS") not in ("1", "0"):
        pytest.exit("run the rclpy tests through launch_scripts/test.sh (private network namespace)", returncode=3)


@pytest.fixture(scope="session")
def ros():
    rclpy.init()
    node = Node("pmf_test_client")
    yield node
    node.destroy_node()
    rclpy.shutdown()


def call(ros, client, request, timeout=10.0):
    future = client.call_async(request)
    rclpy.spin_until_future_complete(ros, future, timeout_sec=timeout)
    assert future.done(), "service call timed out"
    return future.result()


@pytest.fixture(scope="module")
def pmf_node():
    """The node with the default configuration (painting task active)."""
    proc = NodeProcess()
    time.sleep(0.3)
    yield proc
    rc = proc.stop()
    assert rc == 0, f"pmf_node exited with {rc}:\n{proc.output()[-3000:]}"
