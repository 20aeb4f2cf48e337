"""Messages far beyond one UDP datagram (~64 kB) between the Rust node and
rclpy on Fast DDS: a `solve` reply with 20 000 sampled poses (1.1 MB) and
one with 100 000 (5.6 MB) must arrive whole, every pose on the solution
subspace, and a large reply must not break the service for any client
(before the rustdds patch in launch_scripts/, no reply over ~64 kB ever
arrived and every client connected at the time lost the service). Clients
that send 7 MB requests and vanish must not make the node's memory grow: a
request over max_incoming_message_bytes is refused before it is assembled."""
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from conftest import call
from pmf_helpers import ROOT, abrupt_env, load_yaml, pose_to_rt, residuals, task_msg
from pmf_msgs.srv import Solve
from rclpy.node import Node
from rclpy.serialization import serialize_message

TOL = 1e-9


@pytest.fixture(scope="module")
def solve_client(ros, pmf_node):
    c = ros.create_client(Solve, "/pmf_node/solve")
    assert c.wait_for_service(timeout_sec=20.0), pmf_node.output()
    return c


def sampled(t, n, span=0.0):
    return Solve.Request(task=task_msg(t), samples=n, sample_span=span)


def check_samples(t, resp, n):
    """Every solution carries its samples, each on the subspace."""
    assert resp.code == Solve.Response.OK, resp.message
    for s in resp.solutions:
        assert len(s.samples) == (n if s.dof > 0 else 1)
        for p in s.samples:
            R, tr = pose_to_rt(p)
            assert max(residuals(t, R, tr)) < TOL
        pos = np.array([[p.position.x, p.position.y, p.position.z] for p in s.samples])
        if s.dof > 0:
            assert len({tuple(np.round(x, 12)) for x in pos}) == n, "repeated samples"


@pytest.mark.parametrize("n,at_least", [(20_000, 1_000_000), (100_000, 5_000_000)])
def test_large_replies_arrive_whole(ros, solve_client, n, at_least):
    t = load_yaml("painting.yaml")
    t0 = time.monotonic()
    r = call(ros, solve_client, sampled(t, n), timeout=60.0, attempts=1)
    elapsed = time.monotonic() - t0
    size = len(serialize_message(r))
    print(f"solve reply of {size} bytes ({n} samples) in {elapsed:.2f} s")
    assert size >= at_least
    check_samples(t, r, n)


def test_a_large_reply_leaves_the_service_working_for_every_client(ros, solve_client):
    """A second client, connected while a 1 MB reply goes to the first, and
    the first one itself, keep getting their (small) replies."""
    other = Node("pmf_test_other_client")
    try:
        c2 = other.create_client(Solve, "/pmf_node/solve")
        assert c2.wait_for_service(timeout_sec=20.0)
        t = load_yaml("painting.yaml")
        big = call(ros, solve_client, sampled(t, 20_000), timeout=60.0, attempts=1)
        assert big.code == Solve.Response.OK
        for _ in range(3):
            assert call(other, c2, sampled(t, 0)).code == Solve.Response.OK
            assert call(ros, solve_client, sampled(t, 0)).code == Solve.Response.OK
    finally:
        other.destroy_node()


@pytest.mark.parametrize("name,n,span,field", [
    ("painting.yaml", 100_001, 0.0, "samples"),
    ("thirty_two.yaml", 5_000, 0.0, "samples"),  # 32 solutions: 160 000 in all
    ("painting.yaml", 10, float("nan"), "sample_span"),
    ("painting.yaml", 10, -1.0, "sample_span")])
def test_sample_limits_are_named(ros, solve_client, name, n, span, field):
    r = call(ros, solve_client, sampled(load_yaml(name), n, span))
    assert r.code == Solve.Response.INVALID_REQUEST
    assert r.message.startswith(field + ":"), r.message
    assert call(ros, solve_client, sampled(load_yaml("painting.yaml"), 0)).code == Solve.Response.OK


def test_sample_span_bounds_the_unbounded_parameters(ros, solve_client):
    """Painting's translational parameters are unbounded: the samples stay
    within sample_span of the representative's, and fill that window."""
    t = load_yaml("painting.yaml")
    r = call(ros, solve_client, sampled(t, 2_000, 0.05))
    check_samples(t, r, 2_000)
    for s in r.solutions:
        if s.dof == 0:
            continue
        pos = np.array([[p.position.x, p.position.y, p.position.z] for p in s.samples])
        rep = np.array([s.pose.position.x, s.pose.position.y, s.pose.position.z])
        reach = np.linalg.norm(pos - rep, axis=1).max()
        assert 0.03 < reach < 0.05 * np.sqrt(3) + 1e-9, reach
    rclpy.spin_once(ros, timeout_sec=0)


VANISHING_CLIENT = """
import os, sys, time, rclpy
sys.path.insert(0, 'test')
from pmf_helpers import load_yaml, task_msg
from pmf_msgs.srv import Solve
rclpy.init()
n = rclpy.create_node('vanishing_%d' % os.getpid())
c = n.create_client(Solve, '/pmf_node/solve')
c.wait_for_service(timeout_sec=30)
req = Solve.Request(task=task_msg(load_yaml('painting.yaml')))
req.task.name = 'x' * 7_000_000
c.call_async(req)
end = time.monotonic() + 0.5
while time.monotonic() < end:
    rclpy.spin_once(n, timeout_sec=0.05)
os._exit(0)
"""


def rss_mb(pid):
    with open(f"/proc/{pid}/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS")) / 1024


def test_memory_stays_flat_over_100_clients_that_send_7_mb_and_vanish(ros, solve_client, pmf_node):
    """Each client sends a 7 MB request and exits without a goodbye. A request
    over max_incoming_message_bytes (1 MiB) is refused by DDS before it is
    assembled, so the node's RSS stays where it started (before the size
    limit: a plateau of 240–265 MB, ten requests per service history; before
    the rustdds patch's history bound: +8 to 10 MB for every client, for
    good)."""
    pid = pmf_node.proc.pid
    start = rss_mb(pid)
    seen = []
    for batch in range(25):
        procs = [subprocess.Popen([sys.executable, "-c", VANISHING_CLIENT], cwd=ROOT, env=abrupt_env()) for _ in range(4)]
        for p in procs:
            assert p.wait(timeout=120) == 0
        seen.append(rss_mb(pid))
    print(f"node RSS (MB) at the start {start:.0f}, after every 4 vanished clients: "
          + " ".join(f"{m:.0f}" for m in seen))
    # The allocator keeps some of what passing fragments used: tens of MB,
    # never a request's worth per client.
    assert max(seen) - start < 60, f"RSS grew from {start:.0f} MB to {max(seen):.0f} MB"
    assert "refused unread" in pmf_node.output()
    assert call(ros, solve_client, sampled(load_yaml("painting.yaml"), 0)).code == Solve.Response.OK


def test_a_request_over_the_size_limit_gets_no_reply_and_the_service_goes_on(ros, solve_client, pmf_node):
    """A 2 MB request (over the 1 MiB default) is refused by DDS, unread:
    the client gets no reply, the node logs the refusal once, and the next
    request of the same client is answered (the refused sample is marked not
    available, so it holds nothing back)."""
    t = load_yaml("painting.yaml")
    req = sampled(t, 0)
    req.task.name = "n" * 2_000_000
    fut = solve_client.call_async(req)
    rclpy.spin_until_future_complete(ros, fut, timeout_sec=3.0)
    assert not fut.done(), "a request over the limit was answered"
    solve_client.remove_pending_request(fut)
    r = call(ros, solve_client, sampled(t, 0))
    assert r.code == Solve.Response.OK
    refusals = [line for line in pmf_node.output().splitlines() if "a sample of 2000" in line and "refused unread" in line]
    assert len(refusals) == 1, refusals
