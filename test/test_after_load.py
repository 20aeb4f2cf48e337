"""After a long, hostile run the node answers as a fresh one. The module's
node first records its fresh answers, then goes through load a user can
throw at it: clients that send 7 MB requests and vanish, master poses in
bursts at 10 kHz, a hundred bad parameter sets, 200 solve calls at once and
clients killed mid-call. Then a set_task storm while the master streams,
and the force and torque limits cut and restored while guiding, are checked
against what the fresh node said."""
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from conftest import call, parameter, set_parameters
from pmf_helpers import ROOT, UNLIMITED, abrupt_env, load_yaml, task_msg
from pmf_msgs.srv import SetTask, Solve
from pmf_operator import wobbly
from rclpy.qos import QoSProfile
from test_large_replies import VANISHING_CLIENT

# The master goes stale only after 1 s without a pose: this process's 1 kHz
# stream (Python, two cores shared with the node) can stall for 0.1 s, the
# default, and the stale ramp would then scale the wrenches compared here.
NODE_PARAMS = dict(UNLIMITED, master_timeout_s=1.0)
STORM_HZ, STORM_S = 200.0, 2.0

KILLED_MID_CALL = """
import os, sys, rclpy
sys.path.insert(0, 'test')
from pmf_helpers import load_yaml, task_msg
from pmf_msgs.srv import SetTask
rclpy.init()
n = rclpy.create_node('killed_%d' % os.getpid())
c = n.create_client(SetTask, '/pmf_node/set_task')
c.wait_for_service(timeout_sec=30)
c.call_async(SetTask.Request(task=task_msg(load_yaml('painting.yaml'))))
print('sent', flush=True)
rclpy.spin_once(n, timeout_sec=30)
"""


def make_tasks():
    a = task_msg(load_yaml("painting.yaml"))
    b = task_msg(load_yaml("painting.yaml"))
    b.name = "painting_b"
    # The same wall 5 cm nearer: another subspace.
    for e in b.fixed_elements:
        e.position.x -= 0.05
    return a, b


TWO_TASKS = make_tasks()


def answer_of(r):
    """What a set_task answer says, to compare a loaded node with a fresh one."""
    p = r.solution.pose
    return (r.code, r.branch, r.solution_count, r.solution.dof,
            tuple(round(v, 12) for v in (p.position.x, p.position.y, p.position.z,
                                         p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)))


@pytest.fixture(scope="module")
def storm_client(ros, pmf_node):
    """set_task with a reply history as deep as the storm: an rclpy client's
    default (KeepLast 10) drops replies its one thread has not taken yet
    when it lags more than ten calls behind, which is the client's loss, not
    the node's (the node's log counts every answer; see the test)."""
    c = ros.create_client(SetTask, "/pmf_node/set_task", qos_profile=QoSProfile(depth=1000))
    assert c.wait_for_service(timeout_sec=20)
    return c


@pytest.fixture(scope="module")
def fresh_answers(ros, storm_client):
    return [answer_of(call(ros, storm_client, SetTask.Request(task=t))) for t in TWO_TASKS]


@pytest.fixture(scope="module")
def loaded(ros, op, pmf_node, fresh_answers):
    """The hostile run, once for the module."""
    for _ in range(3):
        procs = [subprocess.Popen([sys.executable, "-c", VANISHING_CLIENT], cwd=ROOT, env=abrupt_env()) for _ in range(4)]
        for p in procs:
            assert p.wait(timeout=120) == 0
    for _ in range(2):
        op.stream(1.0, wobbly, rate=10_000.0)
    bad = [parameter("max_force", -1.0), parameter("no_such_parameter", 1.0), parameter("loop_rate_hz", 10.0),
           parameter("max_force", "x")]
    for k in range(100):
        [r] = set_parameters(ros, bad[k % len(bad)])
        assert not r.successful
    solver = ros.create_client(Solve, "/pmf_node/solve", qos_profile=QoSProfile(depth=1000))
    assert solver.wait_for_service(timeout_sec=20)
    futures = [solver.call_async(Solve.Request(task=TWO_TASKS[k % 2])) for k in range(200)]
    end = time.monotonic() + 60
    while not all(f.done() for f in futures) and time.monotonic() < end:
        rclpy.spin_once(ros, timeout_sec=0.05)
    assert all(f.done() and f.result().code == Solve.Response.OK for f in futures)
    for _ in range(4):
        p = subprocess.Popen([sys.executable, "-c", KILLED_MID_CALL], cwd=ROOT, stdout=subprocess.PIPE, text=True,
                             env=abrupt_env())
        assert p.stdout.readline().strip() == "sent"
        p.send_signal(signal.SIGKILL)
        p.wait()
    assert pmf_node.alive()
    return True


def storm(ros, c, seconds, hz):
    """set_task alternating the two tasks at `hz`: (sent index, task index,
    answered at) for every call, and the futures."""
    sent, done = [], {}
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < seconds:
        f = c.call_async(SetTask.Request(task=TWO_TASKS[k % 2]))
        f.add_done_callback(lambda _f, i=k: done.setdefault(i, time.monotonic()))
        sent.append((time.monotonic(), f))
        k += 1
        while time.monotonic() < t0 + k / hz:
            rclpy.spin_once(ros, timeout_sec=max(0.0, t0 + k / hz - time.monotonic()))
    end = time.monotonic() + 10
    while len(done) < len(sent) and time.monotonic() < end:
        rclpy.spin_once(ros, timeout_sec=0.01)
    return sent, done


def node_times_us(output, since):
    """The node's own handling times of set_task calls logged after `since`
    log lines (µs)."""
    lines = output.splitlines()[since:]
    return [float(m.group(1)) for line in lines if "set_task:" in line
            for m in [re.search(r"\(in ([0-9.]+) µs\)", line)] if m]


def test_a_set_task_storm_after_load_is_answered_in_order_as_on_a_fresh_node(
        ros, op, pmf_node, storm_client, fresh_answers, loaded):
    before = len(pmf_node.output().splitlines())
    streaming = threading.Thread(target=op.stream, args=(STORM_S + 1.0, wobbly))
    streaming.start()
    time.sleep(0.3)
    sent, done = storm(ros, storm_client, STORM_S, STORM_HZ)
    streaming.join()
    n = len(sent)
    assert n >= STORM_HZ * STORM_S * 0.9, n
    assert len(done) == n, f"{n - len(done)} of {n} calls unanswered"
    order = sorted(done, key=done.get)
    assert order == sorted(order), "answers came out of order"
    for k, (_, f) in enumerate(sent):
        assert answer_of(f.result()) == fresh_answers[k % 2], (k, f.result().message)
    lat = sorted(done[k] - sent[k][0] for k in range(n))
    took = sorted(node_times_us(pmf_node.output(), before))
    assert len(took) == n, f"the node logged {len(took)} set_task answers for {n} calls"
    print(f"set_task storm after load: {n} calls at {STORM_HZ:.0f} Hz, all answered in order; round trip "
          f"p50 {lat[n // 2] * 1e3:.2f} ms, max {lat[-1] * 1e3:.1f} ms; node time p50 {took[n // 2]:.0f} µs, "
          f"p99 {took[int(0.99 * n)]:.0f} µs, max {took[-1]:.0f} µs")
    # The last task sent is the one guided.
    s = op.last_status()
    assert s.task_name == ("painting_b" if (n - 1) % 2 else "painting"), s.task_name


def wrenches_after(op, t):
    with op.lock:
        return [(at, w.wrench) for at, w in op.wrenches if at > t]


def force_torque(w):
    return (np.array([w.force.x, w.force.y, w.force.z]), np.array([w.torque.x, w.torque.y, w.torque.z]))


def test_force_limits_cut_and_restored_take_effect_at_once_after_load(ros, op, pmf_node, loaded, storm_client):
    """The master held still 0.2 m off the painting wall: the pull is
    saturated at max_force. Set to 0, the wrench is zero; restored, it is
    what it was. Held still, the master takes no power from the wrench, so
    the energy tank never cuts it (moving into the wrench with the tank
    drained, it would be cut until the operator gave energy back: that is
    the passivity the tank exists for, and `tank_energy` in the status
    shows it)."""
    call(ros, storm_client, SetTask.Request(task=TWO_TASKS[0]))
    still = wobbly(0.0)
    stop = threading.Event()

    def hold():
        while not stop.is_set():
            op.stream(0.2, lambda _t: still)

    holder = threading.Thread(target=hold)
    holder.start()
    try:
        time.sleep(1.0)  # past the engage ramp
        t = time.monotonic()
        time.sleep(0.2)
        f0, m0 = force_torque(wrenches_after(op, t)[-1][1])
        assert abs(np.linalg.norm(f0) - 10.0) < 1e-9, f0  # saturated
        for limits, zero in (((0.0, 0.0), True), ((10.0, 1.0), False)):
            r = set_parameters(ros, parameter("max_force", limits[0]), parameter("max_torque", limits[1]))
            assert all(x.successful for x in r)
            answered = time.monotonic()
            time.sleep(0.3)
            # What left the node 20 ms or more after the answer (in flight
            # before it: the previous limit).
            seen = [force_torque(w) for at, w in wrenches_after(op, answered + 0.02)]
            assert len(seen) > 100, len(seen)
            if zero:
                assert all(not f.any() and not m.any() for f, m in seen), "a wrench over a zero limit"
                continue
            # Exactly the wrench before.
            for f, m in seen:
                assert np.allclose(f, f0, atol=1e-9) and np.allclose(m, m0, atol=1e-9), (f, f0, m, m0)
    finally:
        stop.set()
        holder.join()
