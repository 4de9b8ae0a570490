"""Whether a robot's body can do an episode at all.

ALFRED's rooms are rebuilt around where ALFRED's 0.20 m agent could stand, so a larger body may
physically not get where the expert went, and an arm shorter than ALFRED's 1.5 m may reach from
nowhere it can stand what the task needs. Such an episode is reported as "infeasible for this
body", apart from the agent's own failures. The test is lenient (it excuses the agent only where
no policy could succeed). From the start the robot's own moves reach a set of floor points (steps
of ``base.step`` along the axes, the sweep clear, sampled as MoveAhead samples it; as in the
world, a start where the body overlaps furniture can still be left). Then:

- for every pose the expert interacted from, some reached point lies within one step of it
  (episodes without an expert path, procedural scenes built for the largest shipped body, skip
  this);
- every class the task needs (the object, its receptacles, the lamp, a knife for slicing, the
  sink and faucet, fridge or microwave of cleaning, cooling or heating) has an instance whose
  bounding box comes within the arm's reach of a reached point. The box is nearer than any of
  its points the world measures reach to, so what fails this fails in the world. (A class the
  scene lacks altogether is the scene's fault, not the body's, and is not counted.)
"""
from __future__ import annotations

from typing import List, Optional, Set, Tuple

import numpy as np

from prompter_common.task_templates import STATIONS

MAX_POINTS = 40000         # the most floor points one check visits (a 50 m x 50 m house)


def infeasible(world) -> str:
    """'' when the episode loaded in ``world`` is feasible for its body, else why not. Leaves the
    robot where it was."""
    scene = world.scene
    poses = scene.episode.expert_poses
    x0, y0 = world.x, world.y
    reached = _reachable(world, x0, y0)
    step = world.profile.base.step
    for k, (x, y) in enumerate(poses):
        i, j = round((x - x0) / step), round((y - y0) / step)
        if not any((i + di, j + dj) in reached for di in (-1, 0, 1) for dj in (-1, 0, 1)):
            return f"no floor the body reaches within one step of the expert's pose {k + 1} ({x:.2f}, {y:.2f})"
    floor = np.array([(x0 + i * step, y0 + j * step) for i, j in reached])
    for cls in needed_classes(scene.episode):
        near = _nearest(world, cls, floor)    # None: not in the scene at all, which is no body's fault
        if near is not None and near > world.profile.arm.reach:
            return (f"no floor the body reaches lies within the arm's {world.profile.arm.reach:g} m of any {cls} "
                    f"(nearest {near:.2f} m)")
    return ""


def needed_classes(ep) -> List[str]:
    """The classes an episode's task cannot be done without ("Knife" stands for either knife)."""
    need = [c for c in (ep.object, ep.parent, ep.mrecep, ep.toggle) if c]
    if ep.task_type in STATIONS:
        need.append(STATIONS[ep.task_type][0])
    if ep.task_type == "pick_clean_then_place_in_recep":
        need.append("Faucet")
    if ep.sliced:
        need.append("Knife")
    return list(dict.fromkeys(need))


def _nearest(world, cls: str, floor: np.ndarray) -> Optional[float]:
    """Horizontal distance from the nearest of ``floor`` to the nearest bounding box of ``cls``
    (every link of it: a fridge's door too), or None where the scene has no ``cls``."""
    import pybullet as p
    built, best = world.built, None
    classes = ("Knife", "ButterKnife") if cls == "Knife" else (cls,)
    for sid, iid in built.id_of.items():
        if built.labels.get(iid) not in classes or sid not in built.body_of:
            continue
        body = built.body_of[sid]
        for link in range(-1, p.getNumJoints(body, physicsClientId=world.client)):
            lo, hi = p.getAABB(body, link, physicsClientId=world.client)
            dx = np.maximum(np.maximum(lo[0] - floor[:, 0], floor[:, 0] - hi[0]), 0.0)
            dy = np.maximum(np.maximum(lo[1] - floor[:, 1], floor[:, 1] - hi[1]), 0.0)
            d = float(np.min(np.hypot(dx, dy)))
            best = d if best is None else min(best, d)
    return best


def _reachable(world, x0: float, y0: float) -> Set[Tuple[int, int]]:
    step = world.profile.base.step
    seen, todo = {(0, 0)}, [(0, 0)]
    while todo and len(seen) < MAX_POINTS:
        i, j = todo.pop()
        for nb in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if nb not in seen and world.sweep_hit(x0 + i * step, y0 + j * step,
                                                  x0 + nb[0] * step, y0 + nb[1] * step) is None:
                seen.add(nb)
                todo.append(nb)
    return seen
