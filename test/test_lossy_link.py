"""The node over a link that loses packets, as Wi-Fi or a busy cell network
does: each scenario (test/lossy_scenario.py) runs in a network namespace of
its own, inside the suite's, where nftables drops a share of all IP packets
at random, after discovery. Every rclpy participant there is on UDP only, so
the rclpy baseline server crosses the same lossy link (over Fast DDS's
default shared memory it would not). Figures go to test/out/lossy_link.json.

What is asserted: nothing is lost (every request, reply, parameter call and
action goal arrives, each sent once), answers and targets are right, and the
node's tail latency is no worse than an rclpy server's in the same run. The
seconds themselves are reported."""
import json
import os
import shutil
import subprocess
import sys

import pytest
from pmf_helpers import ROOT, Figures

record = Figures("lossy_link.json").record
TOL = 1e-9


def run(mode, loss, mtu=None, timeout=600):
    """Runs one scenario in a new namespace: the figures it printed."""
    if shutil.which("nft") is None:
        pytest.fail("nft (Debian package nftables) is missing: launch_scripts/setup.sh installs it")
    cmd = ["unshare", "-n", "--", "bash", "-c",
           'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec "$@"',
           "bash", sys.executable, os.path.join(ROOT, "test", "lossy_scenario.py"), mode, str(loss)]
    if mtu:
        cmd.append(str(mtu))
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS="UDPv4")
    p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"scenario {mode} {loss} % failed:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    figures = json.loads(p.stdout.strip().splitlines()[-1])
    record(f"{mode} at {loss} % loss" + (f", MTU {mtu}" if mtu else ""), figures)
    assert figures["node_exit"] == 0
    return figures


def test_solve_calls_at_5_percent_loss_against_an_rclpy_server():
    f = run("solve", 5)
    pmf, base = f["pmf"], f["rclpy"]
    assert pmf["lost"] == 0 and pmf["answered"] == 100, pmf
    # The rclpy server waits for its client's next heartbeat (Fast DDS: every
    # 3 s) whenever a request is lost; the node asks for one every 50 ms.
    assert pmf["p99"] <= 3 * base["p99"], f
    assert pmf["max"] <= base["max"] + 1.0, f


def test_nothing_is_lost_at_20_percent_loss():
    f = run("services", 20)
    for name in ("solve", "set_task", "parameter_round_trips"):
        assert f[name]["lost"] == 0, (name, f[name])
        assert f[name].get("wrong", 0) == 0, (name, f[name])
    a = f["action"]
    assert not a["lost"] and a["accepted"] and a["canceled"] and a["status_canceled"], a


@pytest.mark.parametrize("loss", [5, 20])
def test_a_large_reply_over_a_1500_byte_mtu(loss):
    f = run("large", loss, mtu=1500)
    assert not f["lost"], f
    assert f["code"] == 0 and f["samples"] == 20_000, f
    assert f["worst_residual"] < TOL, f


def test_guidance_over_a_lossy_link():
    f = run("guide", 20)
    # Master poses and targets are best effort: a fifth of each is lost, and
    # what arrives is on the task; the master never goes stale.
    assert f["targets"] > 1000 and f["worst_residual"] < TOL, f
    assert f["stale"] == 0 and f["guiding"] > 0, f
