"""ALFRED's human annotations as training and evaluation examples for the instruction parser.

Each annotation of a trajectory is one example: its high-level instruction (``task_desc``), its
step-by-step instructions (``high_descs``) and the trajectory's ground-truth parse, read from
``task_type`` and ``pddl_params``.  The parse's five fields are FILM's (task type, object,
parent receptacle, movable receptacle, sliced); the lamp of look_at_obj_in_light is a sixth the
controller needs, kept out of the exact-match score as FILM keeps it out.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import List, Tuple

FIELDS = ("task_type", "object_target", "parent_target", "mrecep_target", "sliced")
HEADS = FIELDS + ("toggle_target",)


class DataError(ValueError):
    pass


@dataclass(frozen=True)
class Example:
    goal: str
    steps: Tuple[str, ...]
    task_type: str
    object_target: str
    parent_target: str
    mrecep_target: str
    sliced: bool
    toggle_target: str
    source: str            # trajectory directory and annotation index, for error reports

    def label(self, head: str) -> str:
        value = getattr(self, head)
        return str(bool(value)) if head == "sliced" else value

    def parse(self) -> Tuple[str, ...]:
        """The five-field tuple that exact match compares."""
        return tuple(self.label(f) for f in FIELDS)


def split_dir(alfred_root, split: str) -> Path:
    root = Path(alfred_root)
    for d in (root / "json_2.1.0" / split, root / split):
        if d.is_dir():
            return d
    raise DataError(f"no ALFRED split {split!r} under {root} (expected json_2.1.0/{split}/<task>/<trial>/traj_data.json)")


def examples_of(traj: dict, source: str) -> List[Example]:
    try:
        p = traj["pddl_params"]
        anns = traj["turk_annotations"]["anns"]
        fixed = dict(task_type=traj["task_type"], object_target=p["object_target"],
                     parent_target=p["parent_target"], mrecep_target=p["mrecep_target"],
                     sliced=bool(p["object_sliced"]), toggle_target=p["toggle_target"])
        return [Example(goal=a["task_desc"].strip(), steps=tuple(s.strip() for s in a["high_descs"]),
                        source=f"{source}#{i}", **fixed) for i, a in enumerate(anns)]
    except (KeyError, TypeError) as e:
        raise DataError(f"{source}: not an ALFRED traj_data.json (missing {e})") from None


def load_split(alfred_root, split: str) -> List[Example]:
    """Every annotation of every trajectory of ``split``, in a stable (sorted path) order."""
    paths = sorted(split_dir(alfred_root, split).glob("*/*/traj_data.json"))
    if not paths:
        raise DataError(f"split {split!r} has no traj_data.json files")
    out: List[Example] = []
    for path in paths:
        try:
            traj = json.loads(path.read_text())
        except json.JSONDecodeError as e:
            raise DataError(f"{path}: {e}") from None
        out.extend(examples_of(traj, f"{path.parent.parent.name}/{path.parent.name}"))
    return out

