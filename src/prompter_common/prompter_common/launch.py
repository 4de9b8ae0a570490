"""Start the whole graph as separate processes and stop it again (the runner and the benchmark
use this; ``scripts/run_graph.sh`` is the shell equivalent for people).

Run-level switches (DESIGN section 6) are mapped onto the nodes' parameters here, in one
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

NODES = (("prompter_sim_bridge", "sim_bridge"), ("prompter_perception", "language"),
         ("prompter_perception", "vision"), ("prompter_mapping", "semantic_map"),
         ("prompter_llm", "collocation"), ("prompter_controller", "controller"))

# switch -> (node that reads it, parameter name, allowed values or None for free values)
SWITCHES = {
    "vision": ("vision", "mode", ("gt", "noisy", "learned")),
    "noise_strength": ("vision", "noise_strength", None),
    "depth": ("vision", "depth", ("learned", "sensor", "gt")),
    "depth_sensor": ("sim_bridge", "depth_sensor", ("off", "on")),
    "language": ("language", "mode", ("learned", "oracle")),
    "search": ("controller", "search", ("llm", "uniform", "random")),
    "inflation_radius": ("controller", "inflation_radius", None),
    "reach": ("controller", "reach", ("corrected", "raw")),
    "interaction_offset": ("controller", "interaction_offset", ("on", "off")),
    "reach_margin": ("controller", "reach_margin", None),
    "instance_ids": ("controller", "instance_ids", ("stable", "per_frame")),
    "triangulate": ("controller", "triangulate", ("on", "off")),
    "pieces_by_place": ("controller", "pieces_by_place", ("on", "off")),
    "put_alias": ("controller", "put_alias", ("on", "off")),
    "see_through": ("controller", "see_through", ("on", "off")),
    "explore_unseen": ("controller", "explore_unseen", ("on", "off")),
    "same_word": ("controller", "same_word", ("on", "off")),
    "try_where_blocked": ("controller", "try_where_blocked", ("on", "off")),
    "floor_height": ("semantic_map", "floor_height", None),
    "floor_clearing": ("semantic_map", "floor_clearing", None),
    "obstacle_max_depth": ("semantic_map", "obstacle_max_depth", None),
    "profile": ("*", "profile", None),
    "instructions": ("runner", "instructions", ("goal", "goal+steps")),
}


# numeric switches: (lowest, highest, what the error message asks for)
RANGES = {"inflation_radius": (0.0, float("inf"), "metres >= 0"),
          "reach_margin": (0.0, 1.0, "metres from 0 to 1"),
          "noise_strength": (0.0, 1.0, "a number from 0 to 1"),
          "floor_height": (0.0, 1.0, "metres from 0 to 1"),
          "floor_clearing": (0.0, float("inf"), "a ratio >= 0 (0: off)"),
          "obstacle_max_depth": (0.1, 20.0, "metres from 0.1 to 20")}


class SwitchError(ValueError):
    pass


# a switch's value that brings others with it, unless they are set too: the learned network
# numbers instances afresh in every frame, and its depth errs by about a fifth (AbsRel 0.22 on
# held-out frames), so the robot acts only when the target looks half a metre nearer than
# reach unless the target's rays over several frames place it (triangulate: near objects read
# up to 1.7 times too far), takes for a sliced piece whatever pickupable lies where it cut
# (the network never saw one), knows an object it put down by what the network called what
# appeared there (a heated slice looks like a candle), takes no obstacle to lie on the line of
# sight to a target its rays have placed (depth that read it at half its range drew them), and
# the map counts as floor what lies less than 0.25 m above it (the floor read 3% too near at
# 3 m lies 5 cm above it: an obstacle in a 5 cm floor band),
# lets the floor seen in a cell again clear it, and takes obstacles from points read nearer
# than 2 m only (without the last two, 74% of the free cells of an episode's map were obstacles)
IMPLIES = {("vision", "learned"): {"instance_ids": "per_frame", "reach_margin": "0.5", "triangulate": "on",
                                   "pieces_by_place": "on", "put_alias": "on", "see_through": "on",
                                   "floor_height": "0.25", "floor_clearing": "1.0", "obstacle_max_depth": "2.0"},
           # the robot's depth camera: the simulator models it
           ("depth", "sensor"): {"depth_sensor": "on"}}


def parse_sets(items: List[str]) -> Dict[str, str]:
    """``["search=uniform", ...]`` -> dict, checking names and values."""
    out = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep:
            raise SwitchError(f"--set {item!r}: expected key=value")
        if key not in SWITCHES:
            raise SwitchError(f"--set {key}: unknown switch; known: {', '.join(SWITCHES)}")
        allowed = SWITCHES[key][2]
        if allowed and value not in allowed:
            raise SwitchError(f"--set {key}={value}: expected one of {', '.join(allowed)}")
        if key in RANGES:
            lo, hi, what = RANGES[key]
            try:
                if not lo <= float(value) <= hi:
                    raise ValueError
            except ValueError:
                raise SwitchError(f"--set {key}={value}: expected {what}") from None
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
        node, name, _ = SWITCHES[key]
        if node == "runner":
            continue
        section = "/**" if node == "*" else f"/{node}"
        typed = float(value) if key in RANGES else value
        data.setdefault(section, {}).setdefault("ros__parameters", {})[name] = typed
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
        bindir = Path(sys.prefix) / "bin"
        for _pkg, exe in NODES:
            # appended: a graph restarted after a failure keeps the failed one's log above
            log = open(self.log_dir / f"{exe}.log", "a")
            log.write(f"=== {exe} started {time.strftime('%Y-%m-%d %H:%M:%S')} ===\n")
            log.flush()
            self.procs[exe] = subprocess.Popen(
                [str(bindir / exe), "--ros-args", "--params-file", self.params_file],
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
