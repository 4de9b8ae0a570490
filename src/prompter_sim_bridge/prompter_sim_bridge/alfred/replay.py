"""The fidelity check: replay ALFRED's expert plans through the agent's own action path.

For each low action: navigation goes to ``World.step`` as is; an interaction's target is looked up
from its objectId, its mask is that object's ground-truth mask rendered from the current view,
and ``World.step(action, mask)`` applies every rule unrelaxed.  At the end ALFRED's goal
conditions must all hold.  The first failure of a trajectory is its reason.

``prompter-sim-replay --alfred-root DIR --split SPLIT [--limit N | --per-floorplan K] [--profile P] [--workers N]``;
with ``--per-floorplan`` also the success rate of each floor plan, worst first: a rule that fails
on floor plans nobody debugged shows there, not in one overall figure.
"""
from __future__ import annotations

import argparse
import collections
import math
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import List, Optional

from .. import episodes, goals
from ..world import World
from .data import AlfredRoot
from .data import parse_id
from .rebuild import rebuild

INTERACT_KEY = {"PutObject": "receptacleObjectId"}   # every other interaction targets objectId


@dataclass
class Outcome:
    task: str
    success: bool
    reason: str = ""            # short category for the table
    detail: str = ""            # what happened, for the per-trajectory line


def resolve(world, oid: str) -> Optional[str]:
    """The scene id an ALFRED objectId names in the live scene (None if nothing matches)."""
    scene, built = world.scene, world.built
    if scene.object(oid):
        return oid
    if scene.receptacle(oid):
        # a counter rebuilt in two legs (rebuild._leg_ahead): the one in view stands for it
        legs = [r.id for r in scene.receptacles if r.id.startswith(oid + "|") and r.cls == scene.receptacle(oid).cls]
        return max([oid] + legs, key=lambda s: int(world.mask_of(s).sum())) if legs else oid
    parts = oid.split("|")
    if len(parts) == 5 and "Sliced" in parts[4]:
        # ALFRED names one slice ('...|AppleSliced_2'); ours are numbered differently: the one
        # most in view stands for it.
        base = "|".join(parts[:4])
        pieces = [o.id for o in scene.objects if o.id.startswith(base + "|")]
        if pieces:
            return max(pieces, key=lambda s: int(world.mask_of(s).sum()))
        return None
    cls, (x, y, _) = parse_id(oid)
    if cls == "Faucet":                      # our faucet is a part of its sink
        sinks = [r for r in scene.receptacles if r.id in built.faucet_of]
        if sinks:
            return built.faucet_of[min(sinks, key=lambda r: math.hypot(r.x - x, r.y - y)).id]
        return None
    same = [e for e in scene.receptacles + scene.objects if e.cls == cls]
    near = [e for e in same if math.hypot(e.x - x, e.y - y) < 0.05] or \
        [e for e in scene.receptacles + scene.objects if e.id.startswith(oid)]
    if near:
        return near[0].id
    # An id from the floor plan's own layout (object_poses moved the object): the nearest of its
    # class that the camera sees, else the nearest of its class.
    seen = [e for e in same if world.mask_of(e.id).any()] or same
    return min(seen, key=lambda e: math.hypot(e.x - x, e.y - y)).id if seen else None


def classify(action: str, message: str) -> str:
    if action == "MoveAhead":
        return "collision (MoveAhead)"
    for key, name in (("out of reach", "out of reach"), ("nothing under", "target not visible"),
                      ("mask is empty", "target not visible"), ("would hit the robot", "door hits robot"),
                      ("no room", "no room to put"), ("cannot", "rule refused")):
        if key in message:
            return f"{name} ({action})"
    return f"refused ({action})"


def replay(world: World, scene, traj: dict, task: str = "") -> Outcome:
    world.reset(scene)
    for k, a in enumerate(traj["plan"]["low_actions"]):
        api = a["api_action"]
        act = api["action"]
        if act in ("MoveAhead", "RotateLeft", "RotateRight", "LookUp", "LookDown"):
            res = world.step(act)
        else:
            oid = api.get(INTERACT_KEY.get(act, "objectId"), "")
            sid = resolve(world, oid)
            if sid is None:
                return Outcome(task, False, f"target not in scene ({act})", f"step {k} {act}: no object for {oid}")
            mask = world.mask_of(sid)
            if not mask.any():
                return Outcome(task, False, f"target not visible ({act})", f"step {k} {act}: {oid} not in view")
            res = world.step(act, mask)
        if not res.success:
            return Outcome(task, False, classify(act, res.message), f"step {k} {act}: {res.message}")
    visible = [world.built.name_of[i] for i in world.obs.labels if i in world.built.name_of]
    status = goals.evaluate(world.scene, world.holding, visible)
    if not status.satisfied:
        return Outcome(task, False, "goal conditions unmet", f"goal conditions {status.met}/{status.total}")
    return Outcome(task, True)


def run(root: AlfredRoot, tasks: List[str], profile, progress=None, on_failure=None) -> List[Outcome]:
    world = World(profile)
    out = []
    try:
        for task in tasks:
            o = _replay_one(root, world, task)
            out.append(o)
            if not o.success and on_failure:
                on_failure(o)
            if progress:
                progress.update(1)
    finally:
        world.close()
    return out


def _replay_one(root: AlfredRoot, world: World, task: str) -> Outcome:
    try:
        traj = root.traj(root.traj_path(task))
        return replay(world, rebuild(root, task, 0, f"{task}:0"), traj, task)
    except episodes.EpisodeError as e:
        return Outcome(task, False, "bad data", str(e))


def run_parallel(root_dir: str, tasks: List[str], profile, workers: int, progress=None,
                 on_failure=None) -> List[Outcome]:
    """:func:`run` in ``workers`` processes, a World each, one floor plan's trajectories to a
    process at a time (its rebuild caches stay warm); outcomes in the order of ``tasks``."""
    groups = collections.defaultdict(list)
    for t in tasks:
        groups[floor_plan_of(t)].append(t)
    done: dict = {}
    with ProcessPoolExecutor(workers, initializer=_worker_init, initargs=(root_dir, profile)) as pool:
        for fut in as_completed([pool.submit(_worker_run, g) for g in groups.values()]):
            for o in fut.result():
                done[o.task] = o
                if not o.success and on_failure:
                    on_failure(o)
                if progress:
                    progress.update(1)
    return [done[t] for t in tasks]


_WORKER: dict = {}


def _worker_init(root_dir: str, profile) -> None:
    _WORKER["root"], _WORKER["world"] = AlfredRoot(root_dir), World(profile)


def _worker_run(tasks: List[str]) -> List[Outcome]:
    return [_replay_one(_WORKER["root"], _WORKER["world"], t) for t in tasks]


def floor_plan_of(task: str) -> str:
    """ALFRED's task folder ends in its floor plan's number (``pick_and_place_simple-Egg-None-Microwave-4``)."""
    return "FloorPlan" + task.split("/")[0].rsplit("-", 1)[-1]


def per_floor_plan(tasks: List[str], k: int) -> List[str]:
    """The first ``k`` trajectories of every floor plan, in the split's order."""
    seen = collections.Counter()
    out = []
    for task in tasks:
        fp = floor_plan_of(task)
        if seen[fp] < k:
            seen[fp] += 1
            out.append(task)
    return out


def floor_plan_table(outcomes: List[Outcome]) -> str:
    """Replays and success rate per floor plan, the worst first, with each one's first failure."""
    by = collections.defaultdict(list)
    for o in outcomes:
        by[floor_plan_of(o.task)].append(o)
    rows = sorted(by.items(), key=lambda kv: (sum(o.success for o in kv[1]) / len(kv[1]), kv[0]))
    lines = [f"{'floor plan':<13} {'ok':>7} {'rate':>6}  first failure"]
    for fp, group in rows:
        ok = sum(o.success for o in group)
        first = next((o.reason for o in group if not o.success), "")
        lines.append(f"{fp:<13} {ok:>3}/{len(group):<3} {100.0 * ok / len(group):5.1f}%  {first}")
    return "\n".join(lines)


def table(outcomes: List[Outcome]) -> str:
    counts = collections.Counter(o.reason for o in outcomes if not o.success)
    width = max([len(r) for r in counts] + [6])
    lines = [f"{'reason':<{width}}  count"] + [f"{r:<{width}}  {n:5d}" for r, n in counts.most_common()]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-sim-replay", description=__doc__.splitlines()[0])
    ap.add_argument("--alfred-root", default=None, help="ALFRED root (json_2.1.0/, splits/, layouts/)")
    ap.add_argument("--split", default="valid_seen")
    ap.add_argument("--limit", type=int, default=None, help="replay only the first N trajectories")
    ap.add_argument("--per-floorplan", type=int, default=None, metavar="K",
                    help="replay the first K trajectories of every floor plan, and print each floor plan's rate")
    ap.add_argument("--profile", default="alfred_agent", help="robot profile name or YAML path")
    ap.add_argument("--workers", type=int, default=1, help="replay in this many processes (a floor plan each at a time)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error("--workers takes N >= 1")
    if args.per_floorplan is not None and (args.per_floorplan < 1 or args.limit is not None):
        ap.error("--per-floorplan takes K >= 1, and not with --limit")
    if not args.alfred_root:
        ap.error("--alfred-root is required (a folder with json_2.1.0/, splits/ and layouts/)")
    from prompter_common.profile import ProfileError, load_profile
    from tqdm import tqdm
    try:
        profile = load_profile(args.profile)
        root = AlfredRoot(args.alfred_root)
        tasks = root.trajectories(args.split)
        tasks = per_floor_plan(tasks, args.per_floorplan) if args.per_floorplan else tasks[: args.limit]
    except (ProfileError, episodes.EpisodeError) as e:
        print(f"prompter-sim-replay: {e}", file=sys.stderr)
        return 2

    def say(o: Outcome) -> None:
        tqdm.write(f"FAIL {o.task}: {o.detail}", file=sys.stdout)

    with tqdm(total=len(tasks), desc=f"replay {args.split}", unit="traj", file=sys.stderr) as bar:
        if args.workers > 1:
            outcomes = run_parallel(args.alfred_root, tasks, profile, args.workers, bar, say)
        else:
            outcomes = run(root, tasks, profile, bar, say)
    ok = sum(o.success for o in outcomes)
    if ok < len(outcomes):
        print(table(outcomes))
    if args.per_floorplan:
        print(floor_plan_table(outcomes))
        rates = collections.defaultdict(list)
        for o in outcomes:
            rates[floor_plan_of(o.task)].append(o.success)
        low = sum(sum(v) / len(v) < 0.8 for v in rates.values())
        print(f"floor plans below 80%: {low}/{len(rates)}")
    n = len(outcomes)
    print(f"replay success: {ok}/{n} ({100.0 * ok / max(n, 1):.1f}%)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
