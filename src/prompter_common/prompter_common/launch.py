"""Start the whole graph as separate processes and stop it again (the runner and the benchmark
use this; ``scripts/run_graph.sh`` is the shell equivalent for people).

Run-level switches (docs/design.md §11) are mapped onto the nodes' parameters here, in one
place, so every command that runs episodes accepts the same ``--set key=value`` names.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Optional

import yaml

from .switches import IMPLIES, SWITCHES

NODES = (("prompter_sim_bridge", "sim_bridge"), ("prompter_perception", "language"),
         ("prompter_perception", "vision"), ("prompter_mapping", "semantic_map"),
         ("prompter_llm", "collocation"), ("prompter_controller", "controller"))


class SwitchError(ValueError):
    pass


def parse_sets(items: List[str]) -> Dict[str, str]:
    """``["search=uniform", ...]`` -> dict, checking names and values."""
    out = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep:
            raise SwitchError(f"--set {item!r}: expected key=value")
        if key not in SWITCHES:
            raise SwitchError(f"--set {key}: unknown switch; known: {', '.join(SWITCHES)}")
        try:
            SWITCHES[key].check(value)
        except ValueError as e:
            raise SwitchError(f"--set {key}={value}: {e}") from None
        out[key] = value
    vision, depth = out.get("vision", "gt"), out.get("depth")
    if depth == "learned" and vision != "learned" or depth and vision == "noisy":
        raise SwitchError(f"--set depth={depth} does not go with vision={vision} (learned depth needs "
                          f"vision=learned; vision=noisy degrades gt depth)")
    for (key, value), implied in IMPLIES.items():
        if out.get(key) == value:
            for k, v in implied.items():
                out.setdefault(k, v)
    return out


def node_parameters(params_file: Optional[str], sets: Dict[str, str], extra: Dict[str, dict] = None) -> dict:
    """One ROS parameter file's content: the user's file, then the switches, then ``extra``."""
    data = yaml.safe_load(Path(params_file).read_text()) if params_file else {}
    data = data or {}
    for key, value in sets.items():
        switch = SWITCHES[key]
        if switch.node == "runner":
            continue
        section = "/**" if switch.node == "*" else f"/{switch.node}"
        data.setdefault(section, {}).setdefault("ros__parameters", {})[switch.param] = switch.check(value)
    for node, values in (extra or {}).items():
        data.setdefault(f"/{node}", {}).setdefault("ros__parameters", {}).update(values)
    return data


def _tail(log: Path, chars: int = 6000) -> str:
    """The end of a node's log: after a kill, the stacks it printed (a CI run keeps no files)."""
    try:
        return log.read_text(errors="replace")[-chars:]
    except OSError as e:
        return f"(unreadable: {e})"


def _stop_with_parent():
    """In the child, before exec: SIGTERM when the process that started the graph dies (Linux
    prctl PR_SET_PDEATHSIG), so a runner killed outright (a test timeout, kill -9) leaves no
    nodes running on in its ROS domain.  Elsewhere a no-op: stop() is the only stop there."""
    if sys.platform.startswith("linux"):
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)   # PR_SET_PDEATHSIG = 1


def node_executable(pkg: str, exe: str) -> str:
    """Where ``ros2 run PKG EXE`` finds a node: ``lib/PKG/EXE`` under the package's prefix in the
    ament index (a colcon install); else the console script of this Python's environment."""
    try:
        from ament_index_python.packages import get_package_prefix
        path = Path(get_package_prefix(pkg)) / "lib" / pkg / exe
        if path.is_file():
            return str(path)
    except (ImportError, KeyError, ValueError):       # not indexed: PackageNotFoundError is a KeyError
        pass
    return str(Path(sys.prefix) / "bin" / exe)


class Graph:
    """The six nodes as child processes, in their own ROS domain."""

    def __init__(self, parameters: dict, domain_id: Optional[int] = None, log_dir: Optional[str] = None):
        self.dir = tempfile.mkdtemp(prefix="prompter-graph-")
        self.params_file = os.path.join(self.dir, "params.yaml")
        Path(self.params_file).write_text(yaml.safe_dump(parameters))
        self.parameters = parameters
        self.env = dict(os.environ)
        if domain_id is not None:
            self.env["ROS_DOMAIN_ID"] = str(domain_id)
        self.env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        self.env.setdefault("ROS_LOG_DIR", os.path.join(self.dir, "ros_log"))
        self.log_dir = Path(log_dir or self.dir)
        self.procs: Dict[str, subprocess.Popen] = {}

    def start(self):
        for pkg, exe in NODES:
            # appended: a graph restarted after a failure keeps the failed one's log above
            log = open(self.log_dir / f"{exe}.log", "a")
            log.write(f"=== {exe} started {time.strftime('%Y-%m-%d %H:%M:%S')} ===\n")
            log.flush()
            self.procs[exe] = subprocess.Popen(
                [node_executable(pkg, exe), "--ros-args", "--params-file", self.params_file],
                env=self.env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                preexec_fn=_stop_with_parent)
        return self

    def dead(self) -> Optional[str]:
        """Name and exit code of a node that has exited, or None."""
        for name, proc in self.procs.items():
            if proc.poll() is not None:
                tail = (self.log_dir / f"{name}.log").read_text()[-400:].strip().splitlines()
                return f"{name} exited with {proc.returncode}" + (f": {tail[-1]}" if tail else "")
        return None

    def wait_up(self, node, timeout: float = 60.0):
        """Wait until every node is in the graph as seen by ``node`` (a client in the same domain)."""
        names = {exe for _p, exe in NODES}
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            dead = self.dead()
            if dead:
                raise RuntimeError(f"node died while starting: {dead}")
            missing = sorted(names - set(node.get_node_names()))
            unwired = self._unwired(node)
            if not missing and not unwired:
                return
            time.sleep(0.2)
        raise RuntimeError(f"nodes not up after {timeout:.0f} s: " + "; ".join(
            ([f"not in the graph: {', '.join(missing)}"] if missing else []) + ([f"waiting for {', '.join(unwired)}"]
                                                                               if unwired else [])))

    # a node being in the graph is not enough: a frame published before the subscribers are
    # matched is lost, so wait until the topics of one step have every reader they need
    READERS = {"camera/depth/image_raw": 1, "perception/depth/image_raw": 2, "perception/instances/labels": 2,
               "camera/pose": 2, "agent/pose": 1, "semantic_map": 1}

    # and a node is in the graph before its services are: the learned parser creates
    # language/parse only once its model is loaded (seconds on a loaded machine). Each is
    # wanted exactly once: a killed node's servers stay in the graph until its DDS lease ends
    # (Fast DDS: 20 s), and a request sent to those reaches no one.
    SERVICES = ("/language/parse", "/llm/collocation", "/sim/reset_episode", "/sim/evaluate_episode",
                "/semantic_map/reset", "/follow_instruction/_action/send_goal")

    def readers(self) -> Dict[str, int]:
        """The readers each topic of one step needs in this graph's vision mode."""
        readers = dict(self.READERS)
        vision = self.parameters.get("/vision", {}).get("ros__parameters", {})
        mode = vision.get("mode", "gt")
        depth = vision.get("depth", "learned" if mode == "learned" else "gt")
        if mode == "learned":
            # the network reads the RGB frame and the camera pose
            readers.update({"camera/color/image_raw": 1, "camera/pose": 3})
        if depth != "gt":     # depth from the network or the depth camera, never the simulator's
            del readers["camera/depth/image_raw"]
        if depth == "sensor":
            readers["camera/aligned_depth_to_color/image_raw"] = 1
        return readers

    def _unwired(self, node) -> List[str]:
        servers = {s: node.count_services(s) for s in self.SERVICES}
        return [f"{n} reader(s) of {t}" for t, n in self.readers().items() if node.count_subscribers(t) < n] + \
            [f"service {s}" for s, n in servers.items() if n == 0] + \
            [f"{s} to have one server, not {n} (another graph in this ROS domain, or a killed node's "
             "until its DDS lease ends)" for s, n in servers.items() if n > 1]

    def wait_gone(self, node, timeout: float = 60.0):
        """After stop(): wait until this graph's services have left the graph as ``node`` sees
        it, so that a graph started next is not taken to be up through a killed node's servers
        (node names are no test: Fast DDS kept a cleanly stopped node's name here for over 60 s)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            left = [s for s in self.SERVICES if node.count_services(s)]
            if not left:
                return
            time.sleep(0.2)
        raise RuntimeError(f"a stopped graph's services still in the graph after {timeout:.0f} s: {', '.join(left)}")

    def stop(self, timeout: float = 20.0):
        """SIGTERM to every node, then SIGKILL to any still running after ``timeout`` (a node on a
        machine loaded by other graphs can need well over 10 s to shut down)."""
        for proc in self.procs.values():
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)  # rclpy shuts down cleanly on TERM as on INT
        deadline = time.monotonic() + timeout
        for name, proc in self.procs.items():
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.kill(proc.pid, signal.SIGUSR1)  # its log gets every thread's stack: why it hung
                time.sleep(0.5)
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                log = self.log_dir / (name + '.log')
                print(f"[graph] {name} did not stop within {timeout:.0f} s of SIGTERM; killed "
                      f"(its stacks are in {log}); its log ends:\n{_tail(log)}", file=sys.stderr)
        if self.log_dir != Path(self.dir):  # logs asked for elsewhere: the scratch dir can go
            shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
