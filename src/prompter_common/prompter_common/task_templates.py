"""ALFRED's seven task templates: a parsed task -> the ordered (object, action) subtasks.

The expansion follows how ALFRED's expert solves each goal: a Put into an openable
receptacle is wrapped in Open/Close, heating goes through the microwave, cooling through the
fridge, cleaning through the sink and its faucet, slicing needs the knife first, and looking
at an object in light means holding it while switching a lamp on.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Tuple

from . import vocabulary as V

Subtask = Tuple[str, str]


@dataclass
class Task:
    task_type: str
    object_target: str
    parent_target: str = ""
    mrecep_target: str = ""
    toggle_target: str = ""
    sliced: bool = False
    subtasks: List[Subtask] = field(default_factory=list)


class TemplateError(ValueError):
    pass


# the appliance each transforming task goes through, and the classes it can transform
STATIONS = {"pick_clean_then_place_in_recep": ("SinkBasin", V.CLEANABLE),
            "pick_heat_then_place_in_recep": ("Microwave", V.HEATABLE),
            "pick_cool_then_place_in_recep": ("Fridge", V.COOLABLE)}


def goal_allows(task_type: str, obj: str, parent: str = "", mrecep: str = "") -> bool:
    """Whether ALFRED's task generator could pose this goal, by its class rules alone (its
    generator's placement table, not every placement its simulator accepted)."""
    if task_type == "look_at_obj_in_light":
        return not parent and not mrecep
    station = STATIONS.get(task_type)
    if (station and (obj not in station[1] or parent == station[0])) or not parent \
            or not V.can_place(obj, parent, generator=True):
        return False
    if task_type == "pick_and_place_with_movable_recep":
        return bool(mrecep) and V.can_place(obj, mrecep, generator=True) and V.can_place(mrecep, parent, generator=True)
    return not mrecep


def slicing_allowed(task_type: str, obj: str, parent: str = "", mrecep: str = "") -> bool:
    """Whether the goal may ask for a slice of ``obj``: a sliceable object whose slice goes
    where the goal puts it (never in look-at or two-object goals)."""
    piece = obj + "Sliced"
    return (task_type not in ("look_at_obj_in_light", "pick_two_obj_and_place") and obj in V.SLICEABLE
            and piece in V.PICKUPABLE and all(V.can_place(piece, r, generator=True) for r in (parent, mrecep) if r))


def _put(recep: str) -> List[Subtask]:
    if recep in V.OPENABLE:
        return [(recep, "OpenObject"), (recep, "PutObject"), (recep, "CloseObject")]
    return [(recep, "PutObject")]


def _pick(obj: str, sliced: bool) -> List[Subtask]:
    if not sliced:
        return [(obj, "PickupObject")]
    # the knife is put down again so the hand is free for the slice
    return [("Knife", "PickupObject"), (obj, "SliceObject"), ("CounterTop", "PutObject"),
            (obj + "Sliced", "PickupObject")]


def expand(task: Task) -> Task:
    """Fill ``task.subtasks`` from its type and arguments; raises TemplateError when inconsistent."""
    t, obj, parent = task.task_type, task.object_target, task.parent_target
    if t not in V.TASK_TYPES:
        raise TemplateError(f"unknown task type {t!r}")
    if not obj:
        raise TemplateError("no object target")
    needs_parent = t != "look_at_obj_in_light"
    if needs_parent and not parent:
        raise TemplateError(f"{t} needs a parent receptacle")
    held = obj + "Sliced" if task.sliced else obj
    plan = _pick(obj, task.sliced)
    if t == "pick_and_place_simple":
        plan += _put(parent)
    elif t == "pick_two_obj_and_place":
        plan += _put(parent) + [(held, "PickupObject")] + _put(parent)
    elif t == "look_at_obj_in_light":
        if not task.toggle_target:
            raise TemplateError("look_at_obj_in_light needs a lamp (toggle target)")
        plan += [(task.toggle_target, "ToggleObjectOn")]
    elif t == "pick_clean_then_place_in_recep":
        plan += [("SinkBasin", "PutObject"), ("Faucet", "ToggleObjectOn"), ("Faucet", "ToggleObjectOff"),
                 (held, "PickupObject")] + _put(parent)
    elif t == "pick_heat_then_place_in_recep":
        plan += [("Microwave", "OpenObject"), ("Microwave", "PutObject"), ("Microwave", "CloseObject"),
                 ("Microwave", "ToggleObjectOn"), ("Microwave", "ToggleObjectOff"),
                 ("Microwave", "OpenObject"), (held, "PickupObject"), ("Microwave", "CloseObject")] + _put(parent)
    elif t == "pick_cool_then_place_in_recep":
        plan += [("Fridge", "OpenObject"), ("Fridge", "PutObject"), ("Fridge", "CloseObject"),
                 ("Fridge", "OpenObject"), (held, "PickupObject"), ("Fridge", "CloseObject")] + _put(parent)
    elif t == "pick_and_place_with_movable_recep":
        if not task.mrecep_target:
            raise TemplateError("pick_and_place_with_movable_recep needs a movable receptacle")
        plan += [(task.mrecep_target, "PutObject"), (task.mrecep_target, "PickupObject")] + _put(parent)
    task.subtasks = plan
    return task
