"""The shell entry points a user runs: profile check, a node's start-up errors, the graph."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import REPO

BIN = Path(sys.prefix) / "bin"


def bad_profile(tmp_path, old="radius: 0.20", new="radius: -1"):
    text = (REPO / "robot_profiles" / "alfred_agent.yaml").read_text()
    assert old in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(old, new))
    return path


def test_profile_check_reports_each_file_and_fails_if_any_is_bad(tmp_path):
    bad = bad_profile(tmp_path)
    proc = subprocess.run([BIN / "prompter-profile-check", "alfred_agent", str(REPO / "robot_profiles" / "tiago.yaml"),
                           str(bad)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert proc.stdout.split("\n")[:2] == ["ok alfred_agent", "ok tiago"]
    assert proc.stderr.strip().count("\n") == 0  # one line
    assert str(bad) in proc.stderr and "base.radius" in proc.stderr


def test_profile_check_accepts_every_shipped_profile():
    files = sorted((REPO / "robot_profiles").glob("*.yaml"))
    assert len(files) >= 3
    proc = subprocess.run([BIN / "prompter-profile-check", *map(str, files)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("ok ") == len(files)


@pytest.mark.parametrize("exe", ["sim_bridge", "semantic_map", "controller"])
def test_node_started_with_a_bad_profile_exits_nonzero_naming_file_and_field(tmp_path, exe):
    bad = bad_profile(tmp_path)
    proc = subprocess.run([BIN / exe, "--ros-args", "-p", f"profile:={bad}"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    line = proc.stderr.strip().splitlines()[-1]
    assert str(bad) in line and "base.radius" in line


def run_graph(*args, **kw):
    env = dict(os.environ, ROS_DOMAIN_ID=str(int(os.environ["ROS_DOMAIN_ID"]) + 100))
    return subprocess.Popen(["bash", str(REPO / "scripts" / "run_graph.sh"), *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True, **kw)


def graph_pids(out):
    """Node name -> pid, as run_graph.sh reports them."""
    line = next(l for l in out.splitlines() if l.startswith("[graph] pids:"))
    return {k: int(v) for k, v in (item.split("=") for item in line.split(":", 1)[1].split())}


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.slow
def test_run_graph_brings_every_node_up_and_stops_them_cleanly():
    proc = run_graph("--until-up", "--timeout", "90")
    out, _ = proc.communicate(timeout=150)
    assert proc.returncode == 0, out
    assert "all 6 nodes up" in out and "stopped cleanly" in out
    assert "killing" not in out, out  # every node shut down by itself
    pids = graph_pids(out)
    assert sorted(pids) == sorted(["sim_bridge", "language", "vision", "semantic_map", "collocation", "controller"])
    assert not [n for n, pid in pids.items() if alive(pid)], "nodes still running"


@pytest.mark.slow
def test_run_graph_stops_everything_and_names_the_node_that_died():
    proc = run_graph("--timeout", "90")
    lines = []
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        lines.append(line)
        if "all 6 nodes up" in line:
            break
    else:
        proc.kill()
        pytest.fail("graph did not come up:\n" + "".join(lines))
    lines.append(proc.stdout.readline())  # the pids line
    pids = graph_pids("".join(lines))
    os.kill(pids["vision"], signal.SIGKILL)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert "node vision died" in out
    assert not [n for n, pid in pids.items() if alive(pid)], "nodes left running"


@pytest.mark.graph
def test_a_runner_killed_outright_leaves_no_node_running(tmp_path):
    # A test timeout or kill -9 gives Graph.stop() no chance: the nodes must stop by themselves
    # rather than run on in their ROS domain beside the next graph.
    script = ("import sys, time\n"
              "from prompter_common.launch import Graph, node_parameters\n"
              f"g = Graph(node_parameters(None, {{}}), domain_id={int(os.environ['ROS_DOMAIN_ID'])},"
              f" log_dir={str(tmp_path)!r}).start()\n"
              "print(' '.join(f'{n}={p.pid}' for n, p in g.procs.items()), flush=True)\n"
              "time.sleep(120)\n")
    runner = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    pids = {n: int(p) for n, p in (w.split("=") for w in runner.stdout.readline().split())}
    assert len(pids) == 6
    time.sleep(3)
    runner.kill()
    runner.wait()
    deadline = time.monotonic() + 20
    alive = pids
    while alive and time.monotonic() < deadline:
        time.sleep(0.2)
        alive = {n: p for n, p in pids.items() if _running(p)}
    if alive:
        for pid in alive.values():
            os.kill(pid, signal.SIGUSR1)    # every thread's stack to its log
        time.sleep(1.0)
        for pid in alive.values():
            os.kill(pid, signal.SIGKILL)
        logs = "\n".join(f"--- {n}.log\n" + (tmp_path / f"{n}.log").read_text()[-3000:] for n in alive)
        pytest.fail(f"nodes still running 20 s after their runner was killed: {sorted(alive)}\n{logs}")


def _running(pid: int) -> bool:
    try:
        os.waitpid(pid, os.WNOHANG)     # not our child: raises; a zombie of ours is reaped here
    except ChildProcessError:
        pass
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except FileNotFoundError:
        return False
