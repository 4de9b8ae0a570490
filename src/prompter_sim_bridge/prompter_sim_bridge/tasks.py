"""Procedural episodes: a task of one of ALFRED's seven types, sampled so that the scene can
hold it, an instruction in varied English (the project's own phrasings), and the expert plan.

``make_episode(kind, task_type, seed)`` is deterministic: the seed drives one numpy Generator
through the scene, the task's arguments and the wording. A scene that cannot hold the task
(no microwave for heating, nothing sliceable) is replaced by the next scene from the same
stream, so every seed yields an episode.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, List, Optional

import numpy as np

from prompter_common import vocabulary as V
from prompter_common.profile import load_profile
from prompter_common.task_templates import STATIONS, Task, goal_allows, slicing_allowed

from .expert import Expert, ExpertError, Plan
from .goals import evaluate
from .world import house, procedural
from .world.scene import Scene
from .world.world import World

MAX_ATTEMPTS = 40
SLICED_SHARE = 0.3    # about the share of sliced goals in ALFRED's heat/cool/clean/place tasks

PHRASES = {
    "pick_and_place_simple": ["Put {obj} {prep} the {parent}.", "Place {obj} {prep} the {parent}.",
                              "Move {obj} to the {parent}.", "Take {obj} and leave it {prep} the {parent}."],
    "pick_two_obj_and_place": ["Put two {objs} {prep} the {parent}.", "Place both {objs} {prep} the {parent}.",
                               "Move two {objs} to the {parent}."],
    "look_at_obj_in_light": ["Look at {obj} under the {lamp}.", "Examine {obj} by the light of the {lamp}.",
                             "Pick up {obj} and turn on the {lamp}."],
    "pick_clean_then_place_in_recep": ["Put a clean {name} {prep} the {parent}.",
                                       "Rinse {obj} and put it {prep} the {parent}.",
                                       "Wash {obj} in the sink, then place it {prep} the {parent}."],
    "pick_heat_then_place_in_recep": ["Put a heated {name} {prep} the {parent}.",
                                      "Warm {obj} in the microwave and put it {prep} the {parent}.",
                                      "Heat up {obj}, then set it {prep} the {parent}."],
    "pick_cool_then_place_in_recep": ["Put a chilled {name} {prep} the {parent}.",
                                      "Cool {obj} in the fridge and put it {prep} the {parent}.",
                                      "Put a cold {name} {prep} the {parent}."],
    "pick_and_place_with_movable_recep": ["Put {obj} in {mrecep} and move it to the {parent}.",
                                          "Place {mrecep} with {obj} in it {prep} the {parent}.",
                                          "Carry {obj} in {mrecep} to the {parent}."],
}


@dataclass
class Episode:
    scene: Scene          # the start state, with scene.episode filled in
    plan: Plan            # the expert's actions; len(plan) = L*


def _free_instances(scene: Scene, cls: str) -> list:
    """Objects of a class not shut inside a closed container (the expert opens nothing to find)."""
    closed = {r.id for r in scene.receptacles if r.cls in V.OPENABLE and not r.is_open}
    return [o for o in scene.objects if o.cls == cls and o.parent not in closed]


def sample_task(scene: Scene, task_type: str, rng) -> Optional[tuple]:
    """(Task, targets) that this scene can hold, or None."""
    recs = {r.cls for r in scene.receptacles}
    lamps = sorted({o.cls for o in scene.objects if o.cls in V.LIGHT_SOURCES})
    present = sorted({o.cls for o in scene.objects if _free_instances(scene, o.cls)} & set(V.PICKUPABLE))
    options = []
    for obj in present:
        if task_type == "look_at_obj_in_light":
            options += [Task(task_type, obj, toggle_target=lamp) for lamp in lamps]
            continue
        station = STATIONS.get(task_type)
        if station and (station[0] not in recs or obj not in station[1]):
            continue
        if task_type == "pick_two_obj_and_place" and len(_free_instances(scene, obj)) < 2:
            continue
        for parent in sorted(recs):
            if task_type == "pick_and_place_with_movable_recep":
                options += [Task(task_type, obj, parent, mrecep_target=m) for m in sorted(V.MOVABLE_RECEPTACLES)
                            if _free_instances(scene, m) and goal_allows(task_type, obj, parent, m)]
            elif goal_allows(task_type, obj, parent):
                options.append(Task(task_type, obj, parent))
    # a goal already met at the start is no task
    options = [t for t in options if not any(o.parent in {r.id for r in scene.receptacles if r.cls == t.parent_target}
                                             for o in scene.objects if o.cls == t.object_target)]
    if not options:
        return None
    task = options[int(rng.integers(len(options)))]
    knives = [o for o in ("Knife", "ButterKnife") if _free_instances(scene, o)]
    if (knives and "CounterTop" in recs
            and slicing_allowed(task.task_type, task.object_target, task.parent_target, task.mrecep_target)
            and rng.random() < SLICED_SHARE):
        task.sliced = True
    targets = _targets(scene, task)
    if task.sliced:
        targets["Knife"] = _targets(scene, Task(task.task_type, knives[0]))[knives[0]]
    return task, targets


def _targets(scene: Scene, task: Task) -> Dict[str, str]:
    """The instances the expert uses: the parent nearest the start, free objects."""
    a = scene.agent

    def nearest(items):
        return min(items, key=lambda e: (e.x - a.x) ** 2 + (e.y - a.y) ** 2).id
    free = _free_instances(scene, task.object_target)
    targets = {task.object_target: nearest(free)}
    if task.task_type == "pick_two_obj_and_place":
        first = targets[task.object_target]
        targets[task.object_target] = [first, nearest([o for o in free if o.id != first])]
    if task.parent_target:
        targets[task.parent_target] = nearest([r for r in scene.receptacles if r.cls == task.parent_target])
    if task.mrecep_target:
        targets[task.mrecep_target] = nearest(_free_instances(scene, task.mrecep_target))
    return targets


def instruction(task: Task, rng) -> str:
    name = V.natural_name(task.object_target)
    if task.sliced:
        name = f"slice of {name}"
    template = PHRASES[task.task_type][int(rng.integers(len(PHRASES[task.task_type])))]
    text = template.format(obj=V.with_article(name), objs=name + "s", name=name,
                           prep=V.preposition(task.parent_target), parent=V.natural_name(task.parent_target or "Floor"),
                           lamp=V.natural_name(task.toggle_target or "DeskLamp"),
                           mrecep=V.with_article(V.natural_name(task.mrecep_target or "Bowl")))
    return text[0].upper() + text[1:]


def make_episode(episode_id: str, task_type: str, seed: int,
                 scene_maker: Callable[[int, np.random.Generator], Scene], profile="alfred_agent") -> Episode:
    """The episode ``episode_id``: scene, task, instruction and expert plan (L*)."""
    if task_type not in V.TASK_TYPES:
        raise ValueError(f"unknown task type {task_type!r}")
    rng = np.random.default_rng([seed, V.TASK_TYPES.index(task_type)])
    world = World(load_profile(profile))
    try:
        reasons: List[str] = []
        for attempt in range(MAX_ATTEMPTS):
            scene = scene_maker(int(rng.integers(2 ** 31)), rng)
            sampled = sample_task(scene, task_type, rng)
            if sampled is None:
                reasons.append("scene cannot hold the task")
                continue
            task, targets = sampled
            ep = scene.episode
            ep.id, ep.task_type, ep.instruction = episode_id, task_type, instruction(task, rng)
            ep.object, ep.parent, ep.mrecep = task.object_target, task.parent_target, task.mrecep_target
            ep.toggle, ep.sliced = task.toggle_target, task.sliced
            world.reset(scene)
            try:
                plan = Expert(world).solve(task, targets)
            except ExpertError as e:
                reasons.append(str(e))
                continue
            visible = {world.built.name_of[i] for i in world.obs.labels if i in world.built.name_of}
            if not evaluate(world.scene, world.holding, visible).satisfied:
                reasons.append("expert plan did not meet the goal")
                continue
            ep.expert_len = len(plan)
            return Episode(scene, plan)
        raise RuntimeError(f"{episode_id}: no solvable episode in {MAX_ATTEMPTS} scenes; last: {reasons[-3:]}")
    finally:
        world.close()


def room_maker(task_type: str):
    rooms = V.TASK_ROOM_TYPES[task_type]

    def make(seed: int, rng) -> Scene:
        return procedural.generate_room(seed, rooms[int(rng.integers(len(rooms)))])
    return make


def house_maker(seed: int, rng) -> Scene:
    return house.generate_house(seed)
