"""``prompter-run-episode``: one episode through the whole graph.

Starts the six nodes (or uses a running graph with ``--use-running``), resets the episode,
sends its instruction to ``follow_instruction``, evaluates, and prints
``episode ID: success 0/1 gc K/N steps S expert L``.
"""
from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from typing import Callable, Optional

import rclpy
from prompter_interfaces.action import FollowInstruction
from prompter_interfaces.srv import EvaluateEpisode, ResetEpisode
from std_srvs.srv import Trigger

from prompter_common.launch import Graph, SwitchError, node_parameters, parse_sets
from prompter_common.ros.domains import DomainBusy, init_client, require_free
from prompter_common.ros.node_support import LockedActionClient, QueueOnceExecutor
from prompter_sim_bridge.failure_modes import PLAN_FIELDS, failure_mode, plan_matches

from . import episode_args as EA


class Cancelled(RuntimeError):
    """The run was interrupted while an episode was in flight."""


def wait(future, timeout: float, what: str, cancel: Optional[threading.Event] = None,
         watch: Optional[Callable[[], Optional[str]]] = None):
    """The future's result; raises on timeout, on ``cancel``, or as soon as ``watch()`` names a
    problem (a dead node: its answer will never come)."""
    deadline = time.monotonic() + timeout
    n = 0
    while not future.done():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what}: no answer within {timeout:.0f} s")
        if cancel is not None and cancel.is_set():
            raise Cancelled(f"{what}: interrupted")
        n += 1
        if watch is not None and n % 50 == 0:
            problem = watch()
            if problem:
                raise RuntimeError(f"{what}: {problem}")
        time.sleep(0.01)
    return future.result()


def _client(node, kind, name):
    """One client per service and node, kept on the node (not one per call, which piles up)."""
    clients = node.__dict__.setdefault("_prompter_clients", {})
    if name not in clients:
        clients[name] = LockedActionClient(node, kind, name) if kind is FollowInstruction else node.create_client(kind, name)
    return clients[name]


def drop_clients(node):
    """Destroy the action clients ``call`` kept on ``node``, once its executor has stopped:
    destroy_node leaves them, and their handles keep the participant (and the node's name in
    the domain) alive as long as this process runs."""
    for client in node.__dict__.pop("_prompter_clients", {}).values():
        if isinstance(client, LockedActionClient):
            client.destroy()


def call(node, kind, name, request, timeout=30.0, cancel=None, watch=None):
    client = _client(node, kind, name)
    if not client.wait_for_service(timeout_sec=timeout):
        raise TimeoutError(f"service {name} not available after {timeout:.0f} s")
    return wait(client.call_async(request), timeout, name, cancel, watch)


def run_episode(node, episode_id: str, instructions: str = "goal", episode_timeout: float = 900.0,
                picture: str = "", cancel: Optional[threading.Event] = None,
                watch: Optional[Callable[[], Optional[str]]] = None) -> dict:
    """Reset, follow, evaluate one episode on a running graph; returns the episode's record.
    Setting ``cancel`` interrupts it (raises :class:`Cancelled`); ``watch()`` returning a reason
    (a node died) ends it at once with a RuntimeError."""
    t0 = time.monotonic()
    # the map first: the sim's reset publishes the episode's first frame, which the map must keep
    if not call(node, Trigger, "semantic_map/reset", Trigger.Request(), cancel=cancel, watch=watch).success:
        raise RuntimeError("semantic_map/reset failed")
    reset = call(node, ResetEpisode, "sim/reset_episode", ResetEpisode.Request(episode_id=episode_id), 120.0,
                 cancel, watch)
    if not reset.success:
        raise RuntimeError(f"reset {episode_id}: {reset.message}")
    text = reset.instruction
    if instructions == "goal+steps" and reset.step_instructions:
        text = " ".join([text] + list(reset.step_instructions))
    action = _client(node, FollowInstruction, "follow_instruction")
    if not action.wait_for_server(timeout_sec=30):
        raise TimeoutError("follow_instruction action server not available")
    t_follow = time.monotonic()
    # generous: on a machine loaded by other graphs an accepted goal once took over 30 s to say so
    handle = wait(action.send_goal_async(FollowInstruction.Goal(instruction=text, episode_id=episode_id)), 120,
                  "goal", cancel, watch)
    if not handle.accepted:
        raise RuntimeError("follow_instruction goal rejected (the controller follows one instruction at a time: "
                           "is another client's goal running?)")
    try:
        result = wait(handle.get_result_async(), episode_timeout, "follow_instruction", cancel, watch).result
    except BaseException:           # interrupted, timed out or a node died: free the robot for the next goal
        handle.cancel_goal_async()
        raise
    follow_s = time.monotonic() - t_follow
    ev = call(node, EvaluateEpisode, "sim/evaluate_episode", EvaluateEpisode.Request(), cancel=cancel, watch=watch)
    if picture:
        call(node, Trigger, "semantic_map/save_png", Trigger.Request(), cancel=cancel, watch=watch)
    plan, truth = _task(result.plan), _task(ev.ground_truth)
    record = {"episode": episode_id, "instruction": text, "success": bool(ev.goal_satisfied),
              "conditions_met": ev.conditions_met, "conditions_total": ev.conditions_total,
              "steps": ev.steps, "expert_steps": ev.expert_steps, "failed_actions": ev.failed_actions,
              "collisions": ev.collisions, "enclosed_classes": list(ev.enclosed_classes),
              "controller_success": result.success, "reason": result.reason, "plan": plan,
              "plan_correct": plan_matches(plan, truth), "infeasible": ev.infeasible,
              "wall_s": time.monotonic() - t0, "follow_s": follow_s}
    record["failure_mode"] = failure_mode(record)
    return record


def _task(plan) -> dict:
    """A TaskPlan's task tuple as a dict (what the record keeps of the parse)."""
    return {f: getattr(plan, f) for f in PLAN_FIELDS}


def episode_line(r: dict) -> str:
    line = (f"episode {r['episode']}: success {int(r['success'])} gc {r['conditions_met']}/{r['conditions_total']} "
            f"steps {r['steps']} expert {r['expert_steps']}")
    return line + (f" ({r['failure_mode']}: {r['reason']})" if r.get("failure_mode") else "")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="prompter-run-episode", description=__doc__)
    EA.add_scene_args(parser)
    parser.add_argument("--episode", required=True, help="an episode id (prompter-sim-episodes lists them)")
    parser.add_argument("--profile", default=None, help="robot profile (same as --set profile=...)")
    parser.add_argument("--params", default=None, help="ROS parameter file for the nodes")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="run-level switch")
    parser.add_argument("--picture", default="", help="save the final map with the path as this PNG")
    parser.add_argument("--use-running", action="store_true", help="use a graph that is already running")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds for the episode at most")
    args = parser.parse_args(argv)
    try:
        sets = parse_sets(args.set + ([f"profile={args.profile}"] if args.profile else []))
    except SwitchError as e:
        parser.error(str(e))
    extra = {"sim_bridge": {"scenes": EA.scenes(args), "alfred_root": args.alfred_root}}
    if args.picture:
        extra["semantic_map"] = {"png_path": os.path.abspath(args.picture)}
    graph = None
    if not args.use_running:
        domain = int(os.environ.get("ROS_DOMAIN_ID") or 0)
        try:
            require_free([domain])       # a second graph would answer this one's requests
        except DomainBusy as e:
            print(f"prompter-run-episode: {e}; set ROS_DOMAIN_ID, or --use-running", file=sys.stderr)
            return 2
        graph = Graph(node_parameters(args.params, sets, extra)).start()
    init_client(context=rclpy.get_default_context())
    node = rclpy.create_node("prompter_run_episode")
    executor = QueueOnceExecutor(num_threads=2)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    code = 0
    try:
        if graph:
            graph.wait_up(node)
        record = run_episode(node, args.episode, sets.get("instructions", "goal"), args.timeout, args.picture,
                             watch=graph.dead if graph else None)
        print(f"controller: {record['reason']}; {record['steps'] / max(record['follow_s'], 1e-9):.1f} agent steps/s")
        print(episode_line(record))
    except (TimeoutError, RuntimeError) as e:
        dead = graph.dead() if graph else None
        print(f"episode {args.episode}: error: {e}" + (f" ({dead})" if dead else ""), file=sys.stderr)
        code = 1
    except KeyboardInterrupt:
        code = 130
    finally:
        executor.shutdown()
        drop_clients(node)
        node.destroy_node()
        rclpy.try_shutdown()
        if graph:
            graph.stop()
    return code
