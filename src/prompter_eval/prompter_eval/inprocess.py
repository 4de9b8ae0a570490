"""The cores wired together without DDS: world -> perception (gt, or the learned network on
the RGB frame) -> semantic map -> policy.

The graph is the product; this runs the same cores in one process, for fast debugging and
to measure what DDS costs (the benchmark compares steps/s against it). The map is handed to
the policy exactly as the node publishes it (the known window, OccupancyGrid-coded).
"""
from __future__ import annotations

import time
from typing import Optional

from prompter_common.camera import quaternion_to_rotation
from prompter_common.switches import SWITCHES, value
from prompter_common.profile import RobotProfile
from prompter_common.task_templates import Task, expand
from prompter_mapping.semantic_map import SemanticMap
from prompter_sim_bridge.failure_modes import PLAN_FIELDS, plan_matches
from prompter_sim_bridge.feasible import infeasible
from prompter_sim_bridge.goals import enclosed_classes, evaluate
from prompter_sim_bridge.oracle import placement_rows
from prompter_sim_bridge.world.depth_sensor import DepthSensor
from prompter_sim_bridge.world.scene import Scene
from prompter_sim_bridge.world.world import World

from prompter_controller.policy import Frame, MapView, Policy, PolicyParams
from prompter_controller.episode_loop import refusal, run_policy
from prompter_controller.switch_params import policy_params

from .run_log import RunError, RunLog, describe


# the switches the semantic map node reads (each named as the map core's own argument)
MAP_SWITCHES = tuple(k for k, s in SWITCHES.items() if s.node == "semantic_map")
NOT_IN_PROCESS = ("noise_strength",)   # vision=noisy lives in the vision node alone


def frame_of(obs, intrinsics, perceiver=None, stable_ids=None, depth: str = "") -> Frame:
    """The policy's frame: the simulator's depth and instances, or with ``perceiver`` (a
    vision.model.Perceiver) what the network makes of the RGB image.  ``depth``: the vision
    node's parameter (``learned``, ``sensor`` or ``gt``; empty: the mode's own).  ``stable_ids``:
    whether the policy may key its memory by instance id (default: with gt vision only)."""
    from prompter_perception.depth import from_sensor
    position, q = obs.camera_pose
    rotation = quaternion_to_rotation(q)
    estimate, instances, labels = None, obs.instances, obs.labels
    if perceiver is not None:
        estimate, instances, found = perceiver(obs.rgb, rotation)
        labels = {i: c for i, c, _score in found}
    depth = depth or ("learned" if perceiver is not None else "gt")
    depth = {"learned": estimate, "gt": obs.depth}.get(depth) if depth != "sensor" \
        else from_sensor(obs.sensor_depth, estimate)
    return Frame(depth, instances, labels, position, rotation, intrinsics,
                 obs.agent_pose, obs.horizon_deg, stable_ids=perceiver is None if stable_ids is None else stable_ids)


def default_collocation():
    """p(target | landmark) straight from the LLM core, as ``(targets, landmarks) -> (T, L)``."""
    from prompter_llm.collocation import Collocation
    core = Collocation()
    return lambda targets, landmarks: core.probabilities(list(targets), list(landmarks))[0]


def run(scene: Scene, profile: RobotProfile, params: PolicyParams, max_steps: int = 1000,
        world: Optional[World] = None, trace=None, collocation=None, parser=None,
        instructions: str = "goal", perceiver=None, stable_ids=None, map_params: Optional[dict] = None,
        depth: str = "") -> dict:
    """One episode; returns the episode's record (as the graph runner's).  The plan is the oracle
    parse, or with ``parser`` (a LearnedParser) the parse of the instruction text (``instructions``
    goal or goal+steps, as the runner sends it).  ``search=llm`` asks ``collocation(targets,
    landmarks)``, by default the collocation core itself (the embedded model and its warm cache),
    as the graph asks its service; ``search=oracle`` asks the scene, as the graph asks the sim. ``perceiver`` replaces gt vision by the learned network;
    ``map_params`` go to the semantic map (the node's parameters, e.g. ``floor_height``);
    ``depth`` as the vision node's parameter (``sensor`` needs a world with a depth sensor)."""
    own = world is None
    world = world or World(profile, depth_sensor=DepthSensor() if depth == "sensor" else None)
    t0 = time.perf_counter()
    obs = world.reset(scene)
    cannot = infeasible(world)                 # of the scene as it starts, as the sim node says it
    t_follow = time.perf_counter()             # the graph's follow_s, too, starts after the reset
    ep = world.scene.episode
    truth = expand(Task(ep.task_type, ep.object, ep.parent, ep.mrecep, ep.toggle, ep.sliced))
    parsed, refused = truth, ""
    if parser is not None:
        from prompter_perception.language.parser import join
        parse = parser.parse(join(ep.instruction, ep.high_descs if instructions == "goal+steps" else ()))
        parsed, refused = parse.task, refusal(parse.confidence, params.min_confidence)
    plan = parsed.subtasks
    smap = SemanticMap(camera_height=profile.camera.height, **(map_params or {}))
    if params.search == "llm" and collocation is None:
        collocation = default_collocation()
    if params.search == "oracle":            # the scene's placements, as sim/oracle_collocation answers
        collocation = lambda targets, landmarks: placement_rows(world.scene, targets, landmarks)  # noqa: E731
    policy = Policy(profile, params, collocation)
    policy.reset(plan, smap.resolution)
    obs, taken = [obs], [0]      # the observation now (act replaces it), actions taken

    def observe():
        frame = frame_of(obs[0], world.intrinsics, perceiver, stable_ids, depth)
        smap.update(frame.depth, frame.instances, frame.labels, frame.camera_position, frame.camera_rotation,
                    world.intrinsics)
        origin, grids = smap.snapshot()
        return frame, MapView.from_occupancy(origin, smap.resolution, grids)

    def act(decision):
        result = world.step(decision.action, decision.mask)
        taken[0] += 1
        if trace:
            trace(taken[0], decision, result)
        obs[0] = result.observation
        return result.code, result.done, ""

    reason = refused or run_policy(policy, observe, act, max_steps).reason
    names = world.built.name_of
    goal = evaluate(world.scene, world.holding, {names[i] for i in world.obs.labels if i in names})
    record = {"episode": ep.id, "success": goal.satisfied, "conditions_met": goal.met,
              "conditions_total": goal.total, "steps": world.obs.steps, "expert_steps": ep.expert_len,
              "failed_actions": world.obs.failed_actions, "collisions": world.collisions,
              "enclosed_classes": enclosed_classes(world.scene), "task_type": ep.task_type, "reason": reason,
              "plan_correct": plan_matches(_fields(parsed), _fields(truth)), "infeasible": cannot,
              "wall_s": time.perf_counter() - t0, "follow_s": time.perf_counter() - t_follow}
    if own:
        world.close()
    return record


def _fields(task: Task) -> dict:
    """A task's parse as the graph runner records it, for the same comparison."""
    return {f: getattr(task, f) for f in PLAN_FIELDS}


def main(argv=None) -> int:
    """``prompter-inprocess``: the benchmark's episodes through the cores in one process, no
    DDS (gt or learned vision; oracle or learned language); prints the metrics and steps/s, so the graph's
    cost can be read as a ratio against it on the same episodes."""
    import argparse
    import json
    import sys

    from prompter_common.launch import SwitchError, parse_sets
    from prompter_common.profile import ProfileError, load_profile
    from pathlib import Path

    from prompter_sim_bridge import episodes, metrics

    from . import episode_args as EA

    ap = argparse.ArgumentParser(prog="prompter-inprocess", description=main.__doc__.split(";")[0])
    EA.add_episode_args(ap)
    EA.add_set_arg(ap)
    ap.add_argument("--out", default=None,
                    help="a directory: episodes.jsonl as they finish, then summary.json (the benchmark's layout, "
                         "which prompter-benchmark-compare reads)")
    ap.add_argument("--resume", action="store_true", help="continue the run in --out, skipping finished episodes")
    ap.add_argument("--retry-errors", action="store_true",
                    help="with --resume: run again the episodes whose records hold a run error")
    a = ap.parse_args(argv)
    if (a.resume or a.retry_errors) and not a.out:
        ap.error("--resume and --retry-errors need --out")
    if a.retry_errors and not a.resume:
        ap.error("--retry-errors goes with --resume")
    try:
        sets = parse_sets(a.set)
        unsupported = set(sets) & set(NOT_IN_PROCESS)
        if unsupported:
            raise SwitchError(f"not in process: {', '.join(sorted(unsupported))}")
        if sets.get("vision", "gt") not in ("gt", "learned"):
            raise SwitchError(f"vision={sets['vision']} is not in process (gt or learned)")
        profile = load_profile(value(sets, "profile"))
        source = EA.source(a)
        ids = EA.episode_ids(a, source)
    except OSError as e:
        print(f"prompter-inprocess: --ids: {e}", file=sys.stderr)
        return 2
    except (SwitchError, ProfileError, episodes.EpisodeError) as e:
        print(f"prompter-inprocess: {e}", file=sys.stderr)
        return 2
    log = None
    if a.out:
        try:
            log = RunLog(Path(a.out), describe("prompter-inprocess", EA.scenes(a), EA.split(a), ids, sets),
                         a.resume, a.retry_errors)
        except (OSError, RunError) as e:
            print(f"prompter-inprocess: {e}", file=sys.stderr)
            return 2
    params = policy_params(lambda key: value(sets, key))
    collocation = default_collocation() if params.search == "llm" else None
    parser = None
    if value(sets, "language") == "learned":
        from prompter_perception.language.parser import LearnedParser
        parser = LearnedParser()
    perceiver = None
    if value(sets, "vision") == "learned":
        from prompter_perception.vision.model import Perceiver
        perceiver = Perceiver(profile)
    depth = sets.get("depth", "")
    world = World(profile, depth_sensor=DepthSensor() if depth == "sensor" else None)
    wanted = set(ids)
    records = [r for r in log.records if r["episode"] in wanted] if log else []
    t0 = time.monotonic()
    try:
        for eid in ids:
            if log and eid in log.done:
                continue
            rec = run(source.load(eid), profile, params, world=world, collocation=collocation, parser=parser,
                      instructions=value(sets, "instructions"), perceiver=perceiver,
                      stable_ids=value(sets, "instance_ids") == "stable",
                      map_params={k: float(sets[k]) for k in MAP_SWITCHES if k in sets}, depth=depth)
            records.append(rec)
            if log:
                log.add(rec)
            print(f"episode {eid}: success {int(rec['success'])} steps {rec['steps']} ({rec['reason']})", flush=True)
    finally:
        world.close()
    follow = sum(r.get("follow_s", r["wall_s"]) for r in records)    # resets apart, as the benchmark's
    steps_per_s = sum(r['steps'] for r in records) / follow if follow else 0.0
    if a.out:
        config = {"scenes": EA.scenes(a), "split": EA.split(a),
                  "sets": sets, "params": None, "episodes": len(ids), "runner": "prompter-inprocess"}
        summary = metrics.run_summary(records, config, steps_per_s, time.monotonic() - t0)
        (Path(a.out) / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"agent steps/s in process: {steps_per_s:.1f}")
    print(metrics.line(metrics.summarize(records)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
