"""A joinable private network (README "Two commands"): run.sh puts the node in a
named loopback-only namespace, netns.sh joins it, and try.sh talks to the
running node from outside the script that started it; the namespace is
removed when run.sh stops."""
import os
import re
import signal
import subprocess
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def pids_in(name):
    r = subprocess.run(["ip", "netns", "pids", name], capture_output=True, text=True)
    return r.stdout.split() if r.returncode == 0 else []


@pytest.fixture()
def named_node():
    if subprocess.run(["ip", "netns", "add", "pmf-probe"], capture_output=True).returncode != 0:
        pytest.skip("this machine cannot create a named network namespace (ip netns add refused)")
    subprocess.run(["ip", "netns", "delete", "pmf-probe"], check=True)
    name = f"pmf-test-{os.getpid()}"
    env = dict(os.environ, PMF_SKIP_SETUP="1", PMF_NETNS_NAME=name)
    # The suite runs inside a private namespace of its own: the scripts must
    # go to the named one, not stay here.
    env.pop("PMF_IN_NETNS", None)
    env.pop("PMF_NETNS", None)
    run = subprocess.Popen(["bash", "launch_scripts/run.sh"], cwd=ROOT, env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 20.0
    while not pids_in(name) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert pids_in(name), "run.sh did not start the node in its namespace"
    yield name, env, run
    if run.poll() is None:
        run.send_signal(signal.SIGTERM)
        run.wait(timeout=30)


def test_try_sh_joins_the_running_node_and_the_namespace_goes_with_it(named_node):
    name, env, run = named_node
    out = subprocess.run(["bash", "launch_scripts/try.sh", "config/tasks/painting.yaml", "2"], cwd=ROOT,
                         env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert f"joining the running node's namespace '{name}'" in out.stderr
    assert "1 solution(s), DOF 3, complete: True" in out.stdout, out.stdout
    assert "task 'painting' active" in out.stdout, out.stdout
    m = re.search(r"streamed (\d+) master poses .*: (\d+) targets, (\d+) wrenches", out.stdout)
    assert m, out.stdout
    sent, targets, wrenches = map(int, m.groups())
    assert sent > 500 and targets > 0.5 * sent and wrenches > 0.5 * sent, out.stdout
    assert "status while streaming: GUIDING" in out.stdout, out.stdout
    # The namespace has only loopback.
    links = subprocess.run(["ip", "netns", "exec", name, "ip", "-o", "link"], capture_output=True, text=True)
    assert [ln.split(":")[1].strip() for ln in links.stdout.splitlines()] == ["lo"], links.stdout
    # SIGTERM to run.sh stops the node and removes the namespace.
    run.send_signal(signal.SIGTERM)
    run.wait(timeout=30)
    assert not os.path.exists(f"/run/netns/{name}"), run.stdout.read()


def test_a_second_run_sh_with_the_same_name_is_refused(named_node):
    name, env, _ = named_node
    second = subprocess.run(["bash", "launch_scripts/run.sh"], cwd=ROOT, env=env, capture_output=True, text=True,
                            timeout=30)
    assert second.returncode == 1 and f"'{name}' is in use" in second.stderr, second.stderr
    assert pids_in(name), "the first node still runs"
