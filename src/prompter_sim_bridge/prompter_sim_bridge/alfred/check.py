"""The floor plans' own fidelity check, with no trajectory: each receptacle ALFRED records an
interaction pose for (``FloorPlanN-openable.json``) must

1. exist in the rebuilt floor plan;
2. stand where the robot's body can reach: the pose's cell is in the largest connected region of
   the floor plan's free cells that the body fits on (moving between neighbours as MoveAhead
   sweeps), and the body fits at the pose itself;
3. be seen by gt segmentation from that pose, at least ``--min-pixels`` pixels;
4. take its interactions under the world's rules: OpenObject and CloseObject if it opens, and a
   PutObject of the smallest pickupable ALFRED allows there (the test is whether it can take
   anything at all, not a particular object).

``prompter-sim-check-floorplans --alfred-root DIR [--profile P] [--floor-plans A,B] [--out FILE]``
prints a table by floor plan, each unusable receptacle with its first problem, and last
``floor plans: a/b clean; receptacles: c/d usable``.  ``--out`` gets one JSON line per receptacle
as it is checked.
"""
from __future__ import annotations

import argparse
import collections
import json
import sys
from dataclasses import asdict, dataclass
from typing import Dict, Iterable, List, Optional, Set, Tuple

from prompter_common import vocabulary as V
from prompter_common.action_result import ActionResult as R

from ..errors import EpisodeError
from ..world import World, builder, rules
from ..world.scene import SceneObject
from .data import AlfredRoot, FloorPlan, parse_id
from .frames import GRID, thor_to_map, thor_yaw_to_map
from .rebuild import rebuild_floor_plan
from .replay import resolve

MIN_PIXELS = 50       # 0.06% of a 300 x 300 frame: a receptacle's mask ALFRED's agent could aim at
CARRIED = "Checked"   # id prefix of the objects the check carries to each receptacle


@dataclass
class Check:
    floor_plan: str
    receptacle: str          # ALFRED's objectId
    problem: str = ""        # the first problem, "" when usable
    pixels: int = 0          # of its mask from the pose

    @property
    def usable(self) -> bool:
        return not self.problem


def floor_plans(root: AlfredRoot) -> List[str]:
    """Every floor plan with a layout under ``layouts/``, in numeric order."""
    names = {p.name.split("-")[0] for p in (root.root / "layouts").glob("FloorPlan*-layout.npy")}
    return sorted(names, key=lambda n: int(n.replace("FloorPlan", "")))


def put_class(recep_cls: str) -> Optional[str]:
    """The smallest pickupable ALFRED allows on or in this receptacle class."""
    allowed = [o for o in V.RECEPTACLE_OBJECTS.get(recep_cls, ()) if o in V.PICKUPABLE]
    return min(allowed, key=lambda o: (builder.object_radius(o), o)) if allowed else None


def reachable(world: World, fp: FloorPlan) -> Set[Tuple[int, int]]:
    """The largest connected set of the floor plan's free cells that the robot's body fits on,
    two neighbours joined when the sweep between them is clear (sampled as MoveAhead does)."""
    fits = {c for c in fp.free if world.collision_at(*_xy(c)) is None}
    best: Set[Tuple[int, int]] = set()
    left = set(fits)
    while left:
        start = left.pop()
        comp, todo = {start}, [start]
        while todo:
            i, j = todo.pop()
            for nb in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                if nb not in left:
                    continue
                if world.sweep_hit(*_xy((i, j)), *_xy(nb)) is None:
                    left.discard(nb)
                    comp.add(nb)
                    todo.append(nb)
        if len(comp) > len(best):
            best = comp
    return best


def _xy(c: Tuple[int, int]) -> Tuple[float, float]:
    x, y, _ = thor_to_map(c[0] * GRID, 0.0, c[1] * GRID)
    return x, y


def check_floor_plan(root: AlfredRoot, name: str, world: World, min_pixels: int = MIN_PIXELS) -> List[Check]:
    fp = root.floor_plan(name)
    scene = rebuild_floor_plan(root, name)
    # one object per class to carry, outside the walls until it is carried
    far = max(x for w in scene.walls for x in (w.x0, w.x1)) + 5.0
    carried: Dict[str, str] = {}
    for oid in fp.openable:
        cls = put_class(parse_id(oid)[0])
        if cls and cls not in carried:
            carried[cls] = f"{CARRIED}{cls}"
            scene.objects.append(SceneObject(carried[cls], cls, far + 2.0 * len(carried), 0.0,
                                             builder.object_half_height(cls)))
    world.reset(scene)
    world.max_steps = world.max_failures = 10 ** 9        # the check's actions are not an episode
    region = reachable(world, fp)
    return [_check(world, fp, oid, pose, region, carried, min_pixels) for oid, pose in sorted(fp.openable.items())]


def _check(world: World, fp: FloorPlan, oid: str, pose, region, carried, min_pixels) -> Check:
    out = Check(fp.name, oid)
    cls, _ = parse_id(oid)
    sid = resolve(world, oid)
    if sid is None or world.scene.receptacle(sid) is None:
        out.problem = "missing from the rebuild"
        return out
    px, pz, rot, horizon = (float(v) for v in pose)
    if (round(px / GRID), round(pz / GRID)) not in region:
        out.problem = "pose off the body's reachable floor"
        return out
    cam = world.profile.camera
    x, y, _ = thor_to_map(px, 0.0, pz)
    if world.teleport(x, y, thor_yaw_to_map(rot), min(max(horizon, cam.horizon_min_deg), cam.horizon_max_deg)) is None:
        out.problem = f"the body collides with {world.collision_at(x, y)} at the pose"
        return out
    sid = resolve(world, oid)          # again, from the pose: of a counter's two legs, the one in view
    mask = world.mask_of(sid)
    out.pixels = int(mask.sum())
    if out.pixels < min_pixels:
        out.problem = f"seen with {out.pixels} px from the pose (< {min_pixels})"
        return out
    opens = cls in V.OPENABLE
    if opens:
        res = world.step("OpenObject", mask)
        if not res.success and res.code is not R.ALREADY:
            out.problem = f"OpenObject: {res.code.name} ({res.message})"
            return out
        mask = world.mask_of(sid)
    obj = put_class(cls)
    if obj is not None:
        world.holding = None               # a put that failed before left its object in hand
        rules.pickup(world, carried[obj], obj)
        res = world.step("PutObject", mask)
        if not res.success:
            out.problem = f"PutObject {obj}: {res.code.name} ({res.message})"
            return out
    if opens:
        res = world.step("CloseObject", world.mask_of(sid))
        if not res.success:
            out.problem = f"CloseObject: {res.code.name} ({res.message})"
    return out


def table(checks: Iterable[Check]) -> str:
    by = collections.defaultdict(list)
    for c in checks:
        by[c.floor_plan].append(c)
    lines = [f"{'floor plan':<13} {'usable':>8}  first problem"]
    for name in sorted(by, key=lambda n: (sum(c.usable for c in by[n]) / len(by[n]), int(n[9:]))):
        group = by[name]
        bad = [c for c in group if not c.usable]
        first = f"{bad[0].receptacle}: {bad[0].problem}" if bad else ""
        lines.append(f"{name:<13} {sum(c.usable for c in group):>3}/{len(group):<4}  {first}")
    return "\n".join(lines)


def summary(checks: List[Check]) -> str:
    by = collections.defaultdict(list)
    for c in checks:
        by[c.floor_plan].append(c.usable)
    clean = sum(all(v) for v in by.values())
    return (f"floor plans: {clean}/{len(by)} clean; receptacles: {sum(c.usable for c in checks)}/{len(checks)} usable")


def problems(checks: List[Check]) -> str:
    """How many receptacles failed at each step, by class."""
    kinds = collections.Counter((c.problem.split(" (")[0].split(":")[0], parse_id(c.receptacle)[0])
                                for c in checks if not c.usable)
    return "\n".join(f"{n:5d}  {kind}: {cls}" for (kind, cls), n in kinds.most_common())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-sim-check-floorplans", description=__doc__.splitlines()[0])
    ap.add_argument("--alfred-root", required=True, help="ALFRED root (json_2.1.0/, splits/, layouts/)")
    ap.add_argument("--profile", default="alfred_agent", help="robot profile name or YAML path")
    ap.add_argument("--floor-plans", default=None, help="comma-separated names (default: every one under layouts/)")
    ap.add_argument("--min-pixels", type=int, default=MIN_PIXELS, help="the mask a receptacle needs from its pose")
    ap.add_argument("--out", default=None, help="one JSON line per receptacle, written as it is checked")
    args = ap.parse_args(argv)
    from prompter_common.profile import ProfileError, load_profile
    from tqdm import tqdm
    try:
        profile = load_profile(args.profile)
        root = AlfredRoot(args.alfred_root)
        names = floor_plans(root)
        if args.floor_plans:
            wanted = [n.strip() for n in args.floor_plans.split(",") if n.strip()]
            unknown = sorted(set(wanted) - set(names))
            if unknown:
                raise EpisodeError(f"no such floor plan under {root.root / 'layouts'}: {', '.join(unknown)}")
            names = wanted
        out = open(args.out, "w") if args.out else None
    except (ProfileError, EpisodeError, OSError) as e:
        print(f"prompter-sim-check-floorplans: {e}", file=sys.stderr)
        return 2
    world = World(profile)
    checks: List[Check] = []
    try:
        for name in tqdm(names, desc="floor plans", unit="plan", file=sys.stderr):
            try:
                got = check_floor_plan(root, name, world, args.min_pixels)
            except EpisodeError as e:
                print(f"{name}: cannot rebuild: {e}", file=sys.stderr)
                continue
            checks += got
            for c in got:
                if out:
                    out.write(json.dumps(asdict(c)) + "\n")
                if not c.usable:
                    tqdm.write(f"UNUSABLE {c.floor_plan} {c.receptacle}: {c.problem}", file=sys.stdout)
            if out:
                out.flush()
    finally:
        world.close()
        if out:
            out.close()
    print(table(checks))
    if any(not c.usable for c in checks):
        print(problems(checks))
    print(summary(checks))
    return 0


if __name__ == "__main__":
    sys.exit(main())
