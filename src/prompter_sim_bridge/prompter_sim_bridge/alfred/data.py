"""Reading an ALFRED root: trajectories, splits, floor-plan files, validated on the way in.

Layout (ALFRED's own): ``json_2.1.0/<split>/<task>/<trial>/traj_data.json``, ``splits/oct21.json``,
``layouts/FloorPlanN-{layout.npy,openable.json,objects.json}``.  Episode ids are
``<task>/<trial>:<repeat_idx>`` exactly as the split file names them.  A file that lacks a key
the rebuild needs is an :class:`EpisodeError` naming the file and the key, never a KeyError later.
"""
from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path
from typing import Dict, List, NamedTuple, Set, Tuple

import numpy as np

from ..errors import EpisodeError
from .frames import GRID, cell, thor_to_map

# Key paths every traj_data.json must have (dots descend into dicts).
REQUIRED = (
    "task_type", "pddl_params.object_target", "pddl_params.parent_target", "pddl_params.mrecep_target",
    "pddl_params.toggle_target", "pddl_params.object_sliced", "scene.floor_plan", "scene.init_action.x",
    "scene.init_action.z", "scene.init_action.rotation", "scene.init_action.horizon", "scene.object_poses",
    "scene.object_toggles", "scene.dirty_and_empty", "plan.low_actions", "turk_annotations.anns",
)


def error(msg: str) -> Exception:
    return EpisodeError(msg)


def parse_episode_id(episode_id: str) -> Tuple[str, int]:
    """``<task>/<trial>:<repeat_idx>`` -> (``<task>/<trial>``, repeat_idx)."""
    task, sep, rep = str(episode_id).rpartition(":")
    if not sep or not rep.isdigit() or task.count("/") != 1 or not all(task.split("/")):
        raise error(f"unknown episode id {episode_id!r}; ALFRED ids are <task>/<trial>:<repeat_idx>, "
                    "e.g. pick_and_place_simple-Book-None-Desk-305/trial_T20190908_124340_258012:0")
    return task, int(rep)


def load_json(path: Path):
    try:
        return json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise error(f"{path}: no such file") from None
    except (OSError, ValueError) as e:
        raise error(f"{path}: cannot read JSON ({e})") from None


def validate(traj: dict, path) -> dict:
    for key in REQUIRED:
        node = traj
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise error(f"{path}: missing key '{key}'")
            node = node[part]
    for i, a in enumerate(traj["plan"]["low_actions"]):
        if not isinstance(a, dict) or "action" not in a.get("api_action", {}):
            raise error(f"{path}: missing key 'plan.low_actions[{i}].api_action.action'")
    for i, o in enumerate(traj["scene"]["object_poses"]):
        if not isinstance(o, dict) or "objectName" not in o or not {"x", "y", "z"} <= set(o.get("position", {})):
            raise error(f"{path}: missing key 'scene.object_poses[{i}].objectName/position'")
    return traj


class AlfredRoot:
    """One ALFRED root on disk; every read is cached, so a replay of many episodes reads each file once."""

    def __init__(self, root):
        self.root = Path(root)
        if not (self.root / "json_2.1.0").is_dir():
            raise error(f"{self.root}: not an ALFRED root (no json_2.1.0/ folder)")

    # -- trajectories and splits -------------------------------------------------------------
    def traj_path(self, task: str, split: str = None) -> Path:
        splits = [split] if split else sorted(p.name for p in (self.root / "json_2.1.0").iterdir())
        for s in splits:
            path = self.root / "json_2.1.0" / s / task / "traj_data.json"
            if path.is_file():
                return path
        raise error(f"unknown episode {task!r}: no json_2.1.0/<split>/{task}/traj_data.json under {self.root}")

    @lru_cache(maxsize=64)
    def traj(self, path: Path) -> dict:
        return validate(load_json(path), path)

    @lru_cache(maxsize=1)
    def split_file(self) -> dict:
        return load_json(self.root / "splits" / "oct21.json")

    def ids(self, split: str) -> List[str]:
        """Episode ids (one per annotation) in the split file's order."""
        splits = self.split_file()
        if split not in splits:
            raise error(f"unknown split {split!r}; {self.root / 'splits/oct21.json'} has {', '.join(splits)}")
        return [f"{e['task']}:{e['repeat_idx']}" for e in splits[split]]

    def trajectories(self, split: str) -> List[str]:
        """Tasks (``<task>/<trial>``) of a split, each once, in the split file's order."""
        return list(dict.fromkeys(i.rpartition(":")[0] for i in self.ids(split)))

    # -- floor plans --------------------------------------------------------------------------
    @lru_cache(maxsize=16)
    def floor_plan(self, name: str) -> "FloorPlan":
        lay = self.root / "layouts"
        try:
            cells = np.load(lay / f"{name}-layout.npy")
        except (OSError, ValueError) as e:
            raise error(f"{lay / (name + '-layout.npy')}: cannot read ({e})") from None
        openable = load_json(lay / f"{name}-openable.json")
        visited, fixed = self._expert_cells(name)
        return FloorPlan(name, {cell(x, z) for x, z in cells}, visited, openable, fixed)

    def _expert_cells(self, name: str):
        """Cells visited by every expert path recorded in this floor plan (all splits), and the ids of
        the non-pickupable objects their actions name (they are fixed per floor plan)."""
        number = name.replace("FloorPlan", "")
        visited: Set[Tuple[int, int]] = set()
        fixed: Set[str] = set()
        for path in sorted((self.root / "json_2.1.0").glob(f"*/*-{number}/*/traj_data.json")):
            try:
                traj = self.traj(path)
            except EpisodeError:
                continue                      # a broken neighbour must not break this episode
            if traj["scene"]["floor_plan"] != name:
                continue
            visited |= expert_path(traj)
            poses = {o["objectName"].split("_")[0] for o in traj["scene"]["object_poses"]}
            for a in traj["plan"]["low_actions"]:
                for key in ("objectId", "receptacleObjectId"):
                    oid = a["api_action"].get(key)
                    if oid and oid.split("|")[0] not in poses:
                        fixed.add(oid)
        return visited, fixed


class FloorPlan(NamedTuple):
    name: str
    layout: Set[Tuple[int, int]]       # ALFRED's reachable cells
    visited: Set[Tuple[int, int]]      # cells the floor plan's expert paths stand on
    openable: Dict[str, list]          # receptacle id -> [agent x, z, yaw, horizon]
    fixed_ids: Set[str]                # non-pickupable object ids named by the expert plans

    @property
    def free(self) -> Set[Tuple[int, int]]:
        return self.layout | self.visited


def bare_trajectory(fp: FloorPlan) -> dict:
    """A trajectory with no objects, no plan and no instruction, standing at the floor plan's first
    free cell: what the rebuild makes of the floor plan alone."""
    i, j = min(fp.free)
    return {"task_type": "pick_and_place_simple", "plan": {"low_actions": []},
            "scene": {"floor_plan": fp.name, "object_poses": [], "object_toggles": [], "dirty_and_empty": False,
                      "init_action": {"x": i * GRID, "z": j * GRID, "rotation": 0.0, "horizon": 0.0}},
            "pddl_params": {"object_target": "", "parent_target": "", "mrecep_target": "", "toggle_target": "",
                            "object_sliced": False},
            "turk_annotations": {"anns": [{}]}}


def expert_poses(traj: dict) -> List[Tuple[float, float, float]]:
    """THOR (x, z, rotation) of the expert before each low action, and after the last one.
    MoveAhead = 0.25 m along (sin yaw, cos yaw) in THOR x, z; RotateRight adds 90 deg."""
    init = traj["scene"]["init_action"]
    x, z, rot = float(init["x"]), float(init["z"]), float(init["rotation"])
    poses = [(x, z, rot)]
    for a in traj["plan"]["low_actions"]:
        act = a["api_action"]["action"]
        if act == "MoveAhead":
            x += GRID * math.sin(math.radians(rot))
            z += GRID * math.cos(math.radians(rot))
        elif act == "RotateRight":
            rot += 90.0
        elif act == "RotateLeft":
            rot -= 90.0
        poses.append((x, z, rot))
    return poses


def expert_path(traj: dict) -> Set[Tuple[int, int]]:
    """Grid cells the expert stands on."""
    return {cell(x, z) for x, z, _ in expert_poses(traj)}


def parse_id(oid: str) -> Tuple[str, Tuple[float, float, float]]:
    """``Class|x|y|z[|Sub]`` -> (class, map position); a basin is named by its last part."""
    parts = oid.split("|")
    try:
        x, y, z = (float(v) for v in parts[1:4])
    except (ValueError, IndexError):
        raise error(f"malformed ALFRED object id {oid!r}; expected Class|x|y|z") from None
    cls = parts[4] if len(parts) > 4 and parts[4] in ("SinkBasin", "BathtubBasin") else parts[0]
    return cls, thor_to_map(x, y, z)
