"""Whether a robot's body can follow an episode's expert at all.

ALFRED's rooms are rebuilt around where ALFRED's 0.20 m agent could stand, so a larger body may
physically not get where the expert went. Such an episode is reported as "infeasible for this
body", apart from the agent's own failures. The test is lenient (it excuses the agent only where
no policy could succeed): for every pose the expert interacted from, some point within one
step of it must be reachable from the start by the robot's own moves (steps of ``base.step``
along the axes, the sweep clear, sampled as MoveAhead samples it; as in the world, a start
where the body overlaps furniture can still be left). Episodes without an expert path
(procedural scenes, built for the largest shipped body) are always feasible.
"""
from __future__ import annotations

from typing import Set, Tuple

MAX_POINTS = 40000         # the most floor points one check visits (a 50 m x 50 m house)


def infeasible(world) -> str:
    """'' when the episode loaded in ``world`` is feasible for its body, else why not. Leaves the
    robot where it was."""
    scene = world.scene
    poses = scene.episode.expert_poses
    if not poses:
        return ""
    a = scene.agent
    reached = _reachable(world, a.x, a.y)
    step = world.profile.base.step
    for k, (x, y) in enumerate(poses):
        i, j = round((x - a.x) / step), round((y - a.y) / step)
        if not any((i + di, j + dj) in reached for di in (-1, 0, 1) for dj in (-1, 0, 1)):
            return f"no floor the body reaches within one step of the expert's pose {k + 1} ({x:.2f}, {y:.2f})"
    return ""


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
