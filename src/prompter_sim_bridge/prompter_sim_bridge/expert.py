"""The full-knowledge expert: a plan of agent actions that solves an episode, whose length is L*.

Like ALFRED's planner it knows the whole scene: it navigates the robot's own grid (the cells
its MoveAhead steps can reach from the start, 4 headings) with a shortest-path solver, picks a
standing pose from which the target is visible and within reach (and, for doors, from which
the door swings clear of the robot), and interacts with the target's ground-truth mask. Every
action goes through ``World.step``, so the plan obeys exactly the rules the agent meets.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np
import pybullet as p
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from prompter_common.task_templates import Task, expand

from .world import builder, rules
from .world.world import World

MIN_PIXELS = 30          # a target this small in the image is too fragile to act on


class ExpertError(RuntimeError):
    """The expert found no way to do a subtask; the message says which and why."""


@dataclass
class PlanStep:
    action: str
    target: str = ""     # scene id of the interaction target ("" for navigation)


@dataclass
class Plan:
    steps: List[PlanStep] = field(default_factory=list)

    def __len__(self):
        return len(self.steps)


class Grid:
    """The cells MoveAhead reaches from the start pose, and the (cell, heading) state graph."""

    def __init__(self, world: World):
        self.world = world
        a = world.scene.agent
        self.step = world.profile.base.step
        self.yaw0, self.x0, self.y0 = a.yaw, a.x, a.y
        self.n_head = int(round(360.0 / world.profile.base.rotation_deg))
        xs = [v for r in world.scene.rooms for v, _ in r.polygon]
        ys = [v for r in world.scene.rooms for _, v in r.polygon]
        # cell (i, j) = start + i * step * e_u + j * step * e_v, e_u along the start heading
        corners = [self.local(x, y) for x in (min(xs), max(xs)) for y in (min(ys), max(ys))]
        lo = np.floor(np.min(corners, axis=0) / self.step).astype(int)
        hi = np.ceil(np.max(corners, axis=0) / self.step).astype(int)
        self.lo, self.shape = lo, tuple(hi - lo + 1)
        self.free = np.zeros(self.shape, dtype=bool)
        for i in range(self.shape[0]):
            for j in range(self.shape[1]):
                self.free[i, j] = world.collision_at(*self.xy(i, j)) is None
        world._place_robot(world.x, world.y)
        self.graph = self._graph()

    def local(self, x, y):
        c, s = math.cos(self.yaw0), math.sin(self.yaw0)
        dx, dy = x - self.x0, y - self.y0
        return np.array([c * dx + s * dy, -s * dx + c * dy])

    def xy(self, i, j) -> Tuple[float, float]:
        u, v = (i + self.lo[0]) * self.step, (j + self.lo[1]) * self.step
        c, s = math.cos(self.yaw0), math.sin(self.yaw0)
        return self.x0 + c * u - s * v, self.y0 + s * u + c * v

    def cell_of(self, x, y) -> Tuple[int, int]:
        u, v = np.round(self.local(x, y) / self.step).astype(int) - self.lo
        return int(u), int(v)

    def heading_of(self, yaw) -> int:
        return int(round((yaw - self.yaw0) / (2 * math.pi / self.n_head))) % self.n_head

    def node(self, i, j, k) -> int:
        return (i * self.shape[1] + j) * self.n_head + k

    def _graph(self):
        rows, cols = [], []
        n_i, n_j = self.shape
        w = self.world
        for i in range(n_i):
            for j in range(n_j):
                if not self.free[i, j]:
                    continue
                for k in range(self.n_head):
                    here = self.node(i, j, k)
                    rows += [here, here]
                    cols += [self.node(i, j, (k + 1) % self.n_head), self.node(i, j, (k - 1) % self.n_head)]
                    di, dj = self._ahead(k)
                    if 0 <= i + di < n_i and 0 <= j + dj < n_j and self.free[i + di, j + dj]:
                        # the sweep between two free cells must be free too (as MoveAhead checks it)
                        (xa, ya), (xb, yb) = self.xy(i, j), self.xy(i + di, j + dj)
                        if w.collision_at((xa + xb) / 2, (ya + yb) / 2) is None:
                            rows.append(here)
                            cols.append(self.node(i + di, j + dj, k))
        w._place_robot(w.x, w.y)
        n = self.shape[0] * self.shape[1] * self.n_head
        return csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))

    def _ahead(self, k) -> Tuple[int, int]:
        a = 2 * math.pi * k / self.n_head
        return int(round(math.cos(a))), int(round(math.sin(a)))

    def route(self, src: int, dst: int, pred: np.ndarray) -> List[str]:
        """Actions along the shortest path src -> dst given the predecessor row of src."""
        nodes = [dst]
        while nodes[-1] != src:
            nodes.append(int(pred[nodes[-1]]))
        actions = []
        for a, b in zip(reversed(nodes[1:]), reversed(nodes[:-1])):
            ka, kb = a % self.n_head, b % self.n_head
            if ka == kb:
                actions.append("MoveAhead")
            else:
                actions.append("RotateLeft" if kb == (ka + 1) % self.n_head else "RotateRight")
        return actions


class Expert:
    def __init__(self, world: World):
        self.world = world
        self.grid = Grid(world)
        self.plan = Plan()

    # -- the episode ------------------------------------------------------------------------
    def solve(self, task: Task, targets: dict) -> Plan:
        """Execute ``task``'s subtasks; ``targets`` maps a class to the scene id to use for it,
        or to a list of ids taken in turn by each PickupObject (two objects of one class)."""
        queues = {c: list(v) for c, v in targets.items() if isinstance(v, list)}
        for cls, action in expand(task).subtasks:
            if cls in queues:
                if action == "PickupObject":
                    self.current = queues[cls].pop(0)
                sid = self.current
            else:
                sid = self._target_id(cls, targets)
            self.do(action, sid)
        return self.plan

    def _target_id(self, cls: str, targets: dict) -> str:
        if cls in targets:
            return targets[cls]
        scene, w = self.world.scene, self.world
        if cls == "Faucet":
            sink = targets.get("SinkBasin") or next(r.id for r in scene.receptacles if r.cls == "SinkBasin")
            return w.built.faucet_of[sink]
        if cls.endswith("Sliced"):  # the pieces exist only after slicing: take the first
            return next(o.id for o in scene.objects if o.cls == cls)
        candidates = [e for e in scene.receptacles + scene.objects if e.cls == cls]
        if not candidates:
            raise ExpertError(f"no {cls} in the scene")
        return min(candidates, key=lambda e: math.hypot(e.x - w.x, e.y - w.y)).id

    def do(self, action: str, sid: str) -> None:
        """Walk to a pose from which ``action`` on ``sid`` succeeds, and do it."""
        w, g = self.world, self.grid
        here = g.node(*g.cell_of(w.x, w.y), g.heading_of(w.yaw))
        dist, pred = shortest_path(g.graph, indices=here, unweighted=True, return_predecessors=True)
        tried = 0
        for node in self._standing_nodes(sid, dist):
            horizon = self._probe(node, action, sid)
            tried += 1
            if horizon is None:
                continue
            for a in g.route(here, node, pred) + self._tilts(horizon):
                self._act(a)
            self._act(action, sid)
            return
        raise ExpertError(f"{action} {sid}: no standing pose works ({tried} tried)")

    def _act(self, action: str, sid: str = "") -> None:
        w = self.world
        mask = w.mask_of(sid) if sid else None
        result = w.step(action, mask, render=False)     # the next look renders (mask_of, a probe)
        if not result.success:
            raise ExpertError(f"step {w.steps}: {action} {sid} failed: {result.message}")
        self.plan.steps.append(PlanStep(action, sid))

    def _tilts(self, horizon: float) -> List[str]:
        step = self.world.profile.camera.horizon_step_deg
        n = int(round((horizon - self.world.horizon) / step))
        return ["LookDown"] * n if n > 0 else ["LookUp"] * (-n)

    # -- choosing where to stand --------------------------------------------------------------
    def _target_xyz(self, sid: str):
        scene = self.world.scene
        r = scene.receptacle(sid)
        if r is None and scene.object(sid) is None:  # a part (a faucet): where its sink is
            r = scene.receptacle(next(s for s, f in self.world.built.faucet_of.items() if f == sid))
        if r is not None:
            return r.x, r.y, builder.surface(r).z
        o = scene.object(sid)
        return o.x, o.y, o.z

    def _standing_nodes(self, sid: str, dist: np.ndarray):
        """Reachable (cell, heading) nodes facing the target and near enough, nearest path first."""
        g, w = self.grid, self.world
        tx, ty, _ = self._target_xyz(sid)
        reach = w.profile.arm.reach
        half_size = self._half_extent(sid)
        out = []
        for i, j in zip(*np.nonzero(g.free)):
            x, y = g.xy(i, j)
            d = math.hypot(tx - x, ty - y)
            if d - half_size > reach - 0.05 or d < 0.3:
                continue
            facing = g.heading_of(math.atan2(ty - y, tx - x))
            node = g.node(i, j, facing)
            if np.isfinite(dist[node]):
                out.append((dist[node] + 0.5 * d, node))  # prefer short walks, then closeness
        return [n for _, n in sorted(out)[:40]]

    def _half_extent(self, sid: str) -> float:
        r = self.world.scene.receptacle(sid)
        if r is None:
            return 0.0
        sx, sy, _ = builder.recep_size(r)
        return math.hypot(sx, sy) / 2

    def _probe(self, node: int, action: str, sid: str) -> Optional[float]:
        """A horizon from which ``action`` would work at ``node``, or None; looks without acting."""
        w, g = self.world, self.grid
        k = node % g.n_head
        cell = divmod(node // g.n_head, g.shape[1])
        x, y = g.xy(*cell)
        yaw = g.yaw0 + 2 * math.pi * k / g.n_head
        saved = (w.x, w.y, w.yaw, w.horizon)
        tx, ty, tz = self._target_xyz(sid)
        cam = w.profile.camera
        want = math.degrees(math.atan2(cam.height - tz, math.hypot(tx - x, ty - y)))
        options = np.arange(cam.horizon_min_deg, cam.horizon_max_deg + 1e-6, cam.horizon_step_deg)
        options = options[np.abs(((options - w.horizon) / cam.horizon_step_deg) % 1) < 1e-6]
        found = None
        try:
            for h in sorted(options, key=lambda h: abs(h - want))[:3]:
                if w.teleport(x, y, yaw, float(h)) is None:
                    return None
                iid = w.built.id_of.get(sid)
                pixels = int((w.obs.instances == iid).sum())
                if pixels < MIN_PIXELS or rules._reach_distance(w, iid) > w.profile.arm.reach:
                    continue
                if action in ("OpenObject", "CloseObject") and self._door_hits_robot(sid, action):
                    continue
                found = float(h)
                break
        finally:
            w.place(*saved)
        return found

    def _door_hits_robot(self, sid: str, action: str) -> bool:
        b, w = self.world.built, self.world
        if sid not in b.joint_of:
            return False
        body = b.body_of[sid]
        target = w.scene.receptacle(sid)
        _, value = b.joint_of[sid]
        hit = False
        for frac in (0.25, 0.5, 0.75, 1.0):
            p.resetJointState(body, 0, value * frac, physicsClientId=b.client)
            hit = hit or w.robot_hits(body, link=0)
        b.set_open(sid, target.is_open)
        return hit


def replay(world: World, plan: Plan) -> Tuple[bool, str]:
    """Replay a plan from the world's current state through the agent's action path: each
    interaction's mask is its target's ground-truth mask as rendered from the current view."""
    for k, s in enumerate(plan.steps):
        result = world.step(s.action, world.mask_of(s.target) if s.target else None)
        if not result.success:
            return False, f"step {k}: {s.action} {s.target} failed: {result.message}"
    return True, f"{len(plan)} steps"
