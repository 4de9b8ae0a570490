"""``prompter-fuzz``: bad input over DDS to the real graph; no node may die, each fault is named.

Starts the six nodes (procedural scenes, the switches' defaults unless ``--set``), then sends
``--instructions`` hypothesis-drawn instructions to ``language/parse``; malformed frames to every
image input of the vision and map nodes (and bad labels, poses and camera infos to the map's
other inputs), each of which the reading node's log must name; and malformed requests to every
service of every node, found in the graph, each of which must be answered within ``--timeout``
as ``fuzz_cases`` expects. Last, one episode step through the whole graph must still work.
Prints ``fuzz: I instructions, M images, S requests to K services; no node died`` and exits 0,
or names each problem (a node that died, a request with no answer, a fault not named) and
exits 1. What is sent is ``fuzz_cases``'s; this module only puts it on the graph.
"""
from __future__ import annotations

import argparse
import array
import importlib
import os
import re
import sys
import tempfile
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional

import rclpy
from geometry_msgs.msg import PoseStamped
from prompter_interfaces.action import FollowInstruction
from prompter_interfaces.msg import InstanceLabels, SemanticMap
from prompter_interfaces.srv import ExecuteAction, GetCollocation, ParseInstruction, ResetEpisode
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import Trigger

from prompter_common.launch import NODES, Graph, SwitchError, node_parameters, parse_sets
from prompter_common.profile import load_profile
from prompter_common.ros.domains import DomainBusy, init_client, require_free
from prompter_common.ros.node_support import FRAMES, LATCHED, LockedActionClient, QueueOnceExecutor
from prompter_common.switches import SWITCHES

from . import fuzz_cases as F
from .run_episode import call, wait

EPISODE = "procedural/room/pick_and_place_simple/0"
GOOD = "put a washed apple in the fridge"
KINDS = {"labels": InstanceLabels, "pose": PoseStamped}
EXCEPTION = re.compile(r"^[\w.]+(Error|Exception): ")      # the last line of a Python traceback


@dataclass
class Report:
    instructions: int = 0
    images: int = 0
    requests: int = 0
    services: int = 0
    problems: List[str] = field(default_factory=list)
    died: Optional[str] = None
    lines: List[str] = field(default_factory=list)      # what the answers said, for people

    @property
    def ok(self) -> bool:
        return not self.problems and self.died is None

    def line(self) -> str:
        head = (f"fuzz: {self.instructions} instructions, {self.images} images, {self.requests} requests "
                f"to {self.services} services")
        if self.died:
            return f"{head}; {self.died}"
        if self.ok:
            return f"{head}; no node died"
        return f"{head}; no node died, but {len(self.problems)} problems, the first: {self.problems[0][:300]}"


class NodeDied(RuntimeError):
    pass


# -- messages from fuzz_cases' dicts ---------------------------------------------------------------
def _type(name: str):
    """A service type from the graph's name for it (``pkg/srv/Name``; an action's hidden services
    as ``pkg/action/Name_SendGoal``)."""
    pkg, kind, base = name.split("/")
    module = importlib.import_module(f"{pkg}.{kind}")
    if kind == "action":
        action, _, part = base.rpartition("_")
        return getattr(getattr(module, action).Impl, f"{part}Service")
    return getattr(module, base)


def _element(msg, key: str):
    """The message class of the elements of sequence field ``key``."""
    t = msg.SLOT_TYPES[list(msg.get_fields_and_field_types()).index(key)].value_type
    return getattr(importlib.import_module(".".join(t.namespaces)), t.name)


def build(msg, fields: dict):
    """Fill ``msg`` from ``fields`` (nested dicts for nested messages, lists of dicts for
    sequences of them, bytes for uint8[])."""
    for key, value in fields.items():
        if isinstance(value, dict):
            build(getattr(msg, key), value)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            kind = _element(msg, key)
            setattr(msg, key, [build(kind(), v) for v in value])
        elif isinstance(value, bytes):         # uint8[]: an array is taken as it is, not checked per byte
            setattr(msg, key, array.array("B", value) if key == "data" else list(value))
        else:
            setattr(msg, key, value)
    return msg


# -- the fuzz --------------------------------------------------------------------------------------
class Fuzz:
    def __init__(self, graph: Graph, node, width: int, height: int, timeout: float, seed: int):
        self.graph, self.node, self.width, self.height = graph, node, width, height
        self.timeout, self.seed = timeout, seed
        self.report = Report()
        self.unanswered = ""
        self.pubs = {}
        self.action_clients = []          # destroyed by run() once its executor has stopped

    def alive(self, after: str):
        dead = self.graph.dead()
        if dead:
            # its log's last line is of the shutdown; the exception that ended it is above
            raised = [line for line in self._log(dead.split()[0]).splitlines() if EXCEPTION.match(line)]
            # and a node that fails may take a while to exit: the request it got no answer to is named
            unanswered = f"; {self.unanswered} got no answer" if self.unanswered else ""
            self.report.died = f"{dead}" + (f"; it raised {raised[-1][:300]}" if raised else "") + \
                f" (after {after}{unanswered})"
            raise NodeDied(self.report.died)

    def ask(self, kind, name: str, request, what: str, timeout: Optional[float] = None):
        """The answer, or None (a problem noted) when none came in time."""
        try:
            return call(self.node, kind, name, request, timeout or self.timeout, watch=self.graph.dead)
        except (TimeoutError, RuntimeError) as e:
            self.alive(f"{name}: {what}")
            self.unanswered = f"{name}: {what}"
            self.report.problems.append(f"{name}: {what}: {e}")
            return None

    # instructions ---------------------------------------------------------------------------------
    def instructions(self, texts: List[str]):
        said, slowest, unsure = Counter(), 0.0, 0
        least = SWITCHES["min_confidence"].default or 0.0
        for k, text in enumerate(texts):
            t0 = time.monotonic()
            r = self.ask(ParseInstruction, "language/parse", ParseInstruction.Request(instruction=text),
                         f"instruction {k} ({len(text)} characters: {text[:40]!r})")
            self.report.instructions += 1
            if r is None:
                continue
            slowest = max(slowest, time.monotonic() - t0)
            if r.success:
                said["parsed"] += 1
                unsure += r.plan.confidence < least
            elif not r.message.strip():
                self.report.problems.append(f"language/parse: instruction {k} {text[:40]!r} refused without a message")
            else:
                said[r.message] += 1
            if k % 100 == 99:
                self.alive(f"instruction {k}")
        self.alive("the instructions")
        # a parse of gibberish is an answer too: its confidence says it, and the controller refuses it
        self.report.lines.append(f"language/parse: {len(texts)} instructions, slowest answer {slowest:.2f} s: " +
                                 ", ".join(f"{n} {m!r}" for m, n in said.most_common(4)) +
                                 f"; {unsure} parsed less sure than min_confidence {least:g}")

    # frames ---------------------------------------------------------------------------------------
    def _publisher(self, topic: str, kind, qos=FRAMES):
        if topic not in self.pubs:
            self.pubs[topic] = self.node.create_publisher(kind, topic, qos)
        pub = self.pubs[topic]
        deadline = time.monotonic() + 30
        # reliable, but a message sent before a reader is matched is lost to it
        while pub.get_subscription_count() < len(self.node.get_subscriptions_info_by_topic(topic)) or \
                pub.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise RuntimeError(f"{topic}: no reader matched within 30 s")
            time.sleep(0.05)
        return pub

    def _named(self, readers, sizes, fault: str, what: str, timeout: float = 10.0):
        """Wait until each reader's log has gained a line with ``fault``."""
        deadline = time.monotonic() + timeout
        missing = list(readers)
        while missing and time.monotonic() < deadline:
            missing = [r for r in missing if fault not in self._log(r)[sizes[r]:]]
            self.alive(what)
            time.sleep(0.05)
        for r in missing:
            tail = self._log(r)[sizes[r]:].strip().splitlines()
            self.report.problems.append(f"{what}: {r}'s log does not name the fault ({fault[:80]!r}); it "
                                        + (f"gained {tail[-1][:200]!r}" if tail else "gained nothing"))

    def _log(self, name: str) -> str:
        return (self.graph.log_dir / f"{name}.log").read_text(errors="replace")

    def frames(self):
        for k, case in enumerate(F.frame_cases(self.width, self.height, *self._vision())):
            stamp = {"sec": 1000 + k, "nanosec": 0}          # long past: no frame of the sim's has it
            sizes = {r: len(self._log(r)) for r in case.readers}
            for part in case.companions + (case.part,):
                fields = case.fields if part == case.part else F.good_part(part.kind, self.width, self.height)
                msg = build(KINDS.get(part.kind, Image)(), fields)
                build(msg.header, {"stamp": stamp, "frame_id": "camera_color_optical_frame"})
                self._publisher(part.topic, type(msg)).publish(msg)
            self.report.images += 1
            self._named(case.readers, sizes, case.fault, case.name)
            self.alive(case.name)
        pub = self._publisher("camera/camera_info", CameraInfo, LATCHED)
        for name, fields, fault in F.camera_info_cases(self.width, self.height):
            sizes = {r: len(self._log(r)) for r in F.CAMERA_INFO_READERS}
            pub.publish(build(CameraInfo(), fields))
            self.report.images += 1
            self._named(F.CAMERA_INFO_READERS, sizes, fault, f"camera/camera_info: {name}")
            self.alive(f"camera/camera_info: {name}")
        # latched: a reader joining later must not get the last bad one
        self.node.destroy_publisher(self.pubs.pop("camera/camera_info"))

    def _vision(self):
        v = self.graph.parameters.get("/vision", {}).get("ros__parameters", {})
        return v.get("mode", "gt"), v.get("depth")

    # services -------------------------------------------------------------------------------------
    def services(self):
        landmarks = _cached_landmarks()
        todo = []
        for node_name, services in self._discover().items():
            for service, types in services:
                cases = F.service_requests(service, types[0], self.width, self.height, landmarks, self.seed)
                if cases is None:
                    self.report.problems.append(f"{service} ({types[0]}) of {node_name}: the fuzz has no "
                                                "requests for it")
                    continue
                self.report.services += 1
                todo += [(service, types[0], r) for r in cases]
        answers = {}
        for phase in ("unloaded", "any", "loaded"):
            if phase == "loaded":
                self.load()
            for service, type_name, req in todo:
                if req.phase == phase:
                    answers.setdefault(service, []).append(self.request(service, type_name, req))
        for service, said in sorted(answers.items()):
            texts = [s for s in said if s]
            self.report.lines.append(f"{service}: {len(said) - said.count(None)} of {len(said)} answered"
                                     + (f", e.g. {texts[0][:100]!r}" if texts else ""))

    def _discover(self, timeout: float = 10.0) -> dict:
        """node -> its (service, types), once two looks half a second apart agree and each node
        shows rclpy's 7 services at least (discovery of a node's services takes a while)."""
        deadline, last = time.monotonic() + timeout, None
        while True:
            found = {name: sorted(self.node.get_service_names_and_types_by_node(name, "/"))
                     for name in sorted(exe for _pkg, exe in NODES)}
            if found == last and all(len(v) >= 7 for v in found.values()) or time.monotonic() > deadline:
                return found
            last = found
            time.sleep(0.5)

    def load(self):
        if self.ask(Trigger, "semantic_map/reset", Trigger.Request(), "reset") is None:
            return
        r = self.ask(ResetEpisode, "sim/reset_episode", ResetEpisode.Request(episode_id=EPISODE), EPISODE, 120.0)
        if r is not None and not r.success:
            self.report.problems.append(f"sim/reset_episode {EPISODE}: {r.message}")

    def request(self, service: str, type_name: str, req: F.Request) -> Optional[str]:
        """Send one request, check its answer; returns what the answer said (None: no answer)."""
        kind = _type(type_name)
        answer = self.ask(kind, service, build(kind.Request(), req.fields), req.name)
        self.report.requests += 1
        self.alive(f"{service}: {req.name}")
        if answer is None:
            return None
        if kind is FollowInstruction.Impl.SendGoalService:
            answer = {"accepted": answer.accepted, "result": self.result(req, answer)}
        for miss in F.unmet(answer, req.expect):
            self.report.problems.append(f"{service}: {req.name}: {miss}")
        return _said(answer)

    def result(self, req: F.Request, sent):
        """An accepted raw goal's result (cancelled after the timeout: the robot must be free)."""
        if not sent.accepted:
            return None
        kind = FollowInstruction.Impl.GetResultService
        goal_id = build(kind.Request(), {"goal_id": req.fields["goal_id"]})
        r = self.ask(kind, "follow_instruction/_action/get_result", goal_id, f"result of {req.name}", 60.0)
        if r is None:
            cancel = _type("action_msgs/srv/CancelGoal")
            self.ask(cancel, "follow_instruction/_action/cancel_goal",
                     build(cancel.Request(), {"goal_info": {"goal_id": req.fields["goal_id"]}}), f"cancel {req.name}")
            return None
        return r.result

    # after it all, one step through the whole graph -----------------------------------------------
    def still_works(self):
        maps = []
        sub = self.node.create_subscription(SemanticMap, "semantic_map", lambda m: maps.append(m.header.stamp),
                                            LATCHED)
        try:
            self.load()
            step = self.ask(ExecuteAction, "sim/execute_action", ExecuteAction.Request(action="RotateLeft"),
                            "RotateLeft")
            if step is not None:
                deadline = time.monotonic() + 20
                while step.stamp not in maps and time.monotonic() < deadline:
                    time.sleep(0.05)
                if step.stamp not in maps:
                    self.report.problems.append("after the fuzz: no map of a good frame within 20 s (map log: "
                                                f"{self._log('semantic_map').strip().splitlines()[-1][:200]!r})")
            parsed = self.ask(ParseInstruction, "language/parse", ParseInstruction.Request(instruction=GOOD), GOOD)
            if parsed is not None and not parsed.success:
                self.report.problems.append(f"after the fuzz: language/parse {GOOD!r}: {parsed.message}")
            landmarks = _cached_landmarks()
            coll = self.ask(GetCollocation, "llm/collocation", GetCollocation.Request(targets=["Apple"],
                                                                                      landmarks=landmarks), "Apple")
            if coll is not None and not coll.success:
                self.report.problems.append(f"after the fuzz: llm/collocation: {coll.message}")
            self.follow_a_step()
        finally:
            self.node.destroy_subscription(sub)
        self.alive("the episode step after the fuzz")

    def follow_a_step(self):
        """The controller takes one step of the episode loaded, then is cancelled."""
        client = LockedActionClient(self.node, FollowInstruction, "follow_instruction")
        self.action_clients.append(client)
        steps = []
        try:
            if not client.wait_for_server(timeout_sec=self.timeout):
                self.report.problems.append("after the fuzz: follow_instruction not available")
                return
            goal = FollowInstruction.Goal(instruction=GOOD, episode_id=EPISODE)
            handle = wait(client.send_goal_async(goal, feedback_callback=lambda f: steps.append(f.feedback.step)),
                          self.timeout, "goal", watch=self.graph.dead)
            if not handle.accepted:
                self.report.problems.append("after the fuzz: follow_instruction refused a goal")
                return
            result = handle.get_result_async()
            deadline = time.monotonic() + 60
            while not steps and not result.done() and time.monotonic() < deadline:
                time.sleep(0.05)
            handle.cancel_goal_async()
            outcome = wait(result, 60, "follow_instruction", watch=self.graph.dead).result
            if not steps:
                self.report.problems.append(f"after the fuzz: the controller took no step ({outcome.reason})")
        except (TimeoutError, RuntimeError) as e:
            self.alive("follow_instruction after the fuzz")
            self.report.problems.append(f"after the fuzz: follow_instruction: {e}")
        # (not client.destroy() here: rclpy 7.1 frees its handle before the spinning executor
        # lets go of it, and that thread dies; run() destroys it once the executor has stopped)


def _said(answer) -> str:
    """The first message, reason or failure reason an answer gives."""
    for key in ("message", "reason", "failure_reason"):
        text = F.values(answer, key)[0] or F.values(answer, f"result.{key}")[0] or ""
        if isinstance(text, str) and text:
            return text
    reasons = [r for r in F.values(answer, "results.*.reason") if r]
    return reasons[0] if reasons else ""


def _cached_landmarks() -> List[str]:
    """The landmarks of the shipped score cache: a query of them is answered without the model."""
    import json
    from prompter_llm.collocation import WARM_DIR
    files = sorted(WARM_DIR.glob("*.json"))
    return json.loads(files[0].read_text())["landmarks"] if files else ["Fridge", "CounterTop"]


def run(n: int = 1000, seed: int = 0, sets: Optional[dict] = None, params: Optional[str] = None,
        log_dir: Optional[str] = None, timeout: float = 30.0, say=print) -> Report:
    """Start a graph, fuzz it, stop it; returns the report (``say`` gets what it has to say)."""
    sets = sets or {}
    log_dir = Path(log_dir or tempfile.mkdtemp(prefix="prompter-fuzz-"))
    log_dir.mkdir(parents=True, exist_ok=True)
    parameters = node_parameters(params, sets, {"sim_bridge": {"scenes": "procedural"},
                                                "semantic_map": {"png_path": str(log_dir / "map.png")}})
    camera = load_profile(sets.get("profile") or SWITCHES["profile"].default).camera
    texts = F.instructions(n, seed)
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    require_free([domain])               # DomainBusy: another graph would answer for this one
    graph = Graph(parameters, domain_id=domain, log_dir=str(log_dir)).start()
    ctx = init_client(domain)
    node = rclpy.create_node("prompter_fuzz", context=ctx)
    executor = QueueOnceExecutor(num_threads=2, context=ctx)
    executor.add_node(node)
    threading.Thread(target=executor.spin, daemon=True).start()
    fuzz = Fuzz(graph, node, camera.width, camera.height_px, timeout, seed)
    say(f"fuzz: graph in ROS domain {domain}, logs in {log_dir}")
    try:
        graph.wait_up(node, timeout=120.0)
        for step in (fuzz.services, lambda: fuzz.instructions(texts), fuzz.frames, fuzz.still_works):
            step()
    except NodeDied:
        pass
    except RuntimeError as e:      # the graph did not come up, or a topic found no reader
        fuzz.report.problems.append(str(e))
    finally:
        executor.shutdown()
        for client in fuzz.action_clients:     # destroy_node leaves action clients, and their
            client.destroy()                   # handles keep the participant (and its name) alive
        node.destroy_node()
        ctx.try_shutdown()
        graph.stop()
    for line in fuzz.report.lines + fuzz.report.problems:
        say(f"  {line}")
    return fuzz.report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-fuzz", description=__doc__.splitlines()[0])
    ap.add_argument("--instructions", type=int, default=1000, help="instructions drawn for language/parse")
    ap.add_argument("--seed", type=int, default=0, help="seed of the drawn instructions and goal ids")
    ap.add_argument("--params", default=None, help="ROS parameter file for the nodes")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a run-level switch (README)")
    ap.add_argument("--log-dir", default=None, help="where the nodes' logs go (default: a new temporary folder)")
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds a request may take to be answered")
    args = ap.parse_args(argv)
    try:
        sets = parse_sets(args.set)
    except SwitchError as e:
        ap.error(str(e))
    t0 = time.monotonic()
    try:
        report = run(args.instructions, args.seed, sets, args.params, args.log_dir, args.timeout)
    except DomainBusy as e:
        print(f"prompter-fuzz: {e}; set ROS_DOMAIN_ID", file=sys.stderr)
        return 2
    print(f"  wall time {time.monotonic() - t0:.0f} s")
    print(report.line())
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(main())
