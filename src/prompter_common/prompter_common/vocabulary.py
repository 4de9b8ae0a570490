"""ALFRED's vocabulary: object classes, where each may be placed, and what can be done to it.

The facts live in ``data/vocabulary.json`` (taken once from ALFRED's gen/constants.py, MIT
licence, plus the placements its expert demonstrations show its simulator accepted) so that the sim, the parser and the controller agree on one table and the project
runs without an ALFRED download.  Everything here is immutable: a consumer cannot change a
rule for everyone else by accident.
"""
from __future__ import annotations

import difflib
import json
import re
from pathlib import Path
from types import MappingProxyType
from typing import Mapping, Tuple

_DATA = json.loads((Path(__file__).resolve().parent / "data" / "vocabulary.json").read_text())

SOURCE: str = _DATA["source"]

# ALFRED's 108 classes first, in ALFRED's order (so ALFRED class ids stay valid), then the
# sliced classes its table names, then Faucet (toggled in ALFRED's clean plans, absent from OBJECTS).
OBJECTS: Tuple[str, ...] = tuple(_DATA["objects"]) + tuple(_DATA["sliced"]) + tuple(_DATA["extra_objects"])

# ALFRED's task generator's table (what its goals and our procedural scenes use) ...
GENERATOR_RECEPTACLE_OBJECTS: Mapping[str, frozenset] = MappingProxyType(
    {r: frozenset(objs) for r, objs in _DATA["receptacle_objects"].items()})
# ... and the placements its simulator also accepted in the expert demonstrations (a knife in a
# fridge).  What the sim's Put allows is the union of both.
OBSERVED_PLACEMENTS: Mapping[str, frozenset] = MappingProxyType(
    {r: frozenset(objs) for r, objs in _DATA["observed_placements"].items()})
RECEPTACLE_OBJECTS: Mapping[str, frozenset] = MappingProxyType(
    {r: GENERATOR_RECEPTACLE_OBJECTS.get(r, frozenset()) | OBSERVED_PLACEMENTS.get(r, frozenset())
     for r in sorted(set(GENERATOR_RECEPTACLE_OBJECTS) | set(OBSERVED_PLACEMENTS))})
RECEPTACLES: Tuple[str, ...] = tuple(sorted(RECEPTACLE_OBJECTS))

# Pickupable = placeable somewhere: ALFRED has no separate list, its receptacle table is the truth.
_PLACEABLE = frozenset().union(*RECEPTACLE_OBJECTS.values())
PICKUPABLE: Tuple[str, ...] = tuple(c for c in OBJECTS if c in _PLACEABLE)

SLICED_FROM: Mapping[str, str] = MappingProxyType(dict(_DATA["sliced"]))  # "AppleSliced" -> "Apple"

# ALFRED's openable classes plus Laptop, which AI2-THOR opens and closes too.
OPENABLE: Tuple[str, ...] = tuple(_DATA["openable"]) + tuple(_DATA["extra_openable"])
# Everything ToggleObjectOn/Off may target; LIGHT_SOURCES are the look_at_obj_in_light lamps.
TOGGLEABLE: Tuple[str, ...] = tuple(_DATA["toggleable"])
LIGHT_SOURCES: Tuple[str, ...] = tuple(_DATA["light_sources"])
SLICEABLE: Tuple[str, ...] = tuple(_DATA["sliceable"])
# What slices: ALFRED's check is '"Knife" in held objectId', so a butter knife cuts too.
KNIVES: Tuple[str, ...] = ("Knife", "ButterKnife")
HEATABLE: Tuple[str, ...] = tuple(_DATA["heatable"])
COOLABLE: Tuple[str, ...] = tuple(_DATA["coolable"])
CLEANABLE: Tuple[str, ...] = tuple(_DATA["cleanable"])
MOVABLE_RECEPTACLES: Tuple[str, ...] = tuple(_DATA["movable_receptacles"])

TASK_TYPES: Tuple[str, ...] = tuple(_DATA["task_types"])
TASK_ROOM_TYPES: Mapping[str, Tuple[str, ...]] = MappingProxyType(
    {t: tuple(rooms) for t, rooms in _DATA["task_room_types"].items()})

# The 24 large-object channels of the Prompter/FILM semantic map, in its channel order.
LANDMARKS: Tuple[str, ...] = tuple(_DATA["landmarks"])

_KNOWN = frozenset(OBJECTS)
_BY_LOWER = {c.lower(): c for c in OBJECTS}
_ALLOWED = {o: frozenset(r for r, objs in RECEPTACLE_OBJECTS.items() if o in objs) for o in OBJECTS}
_GENERATED = {o: frozenset(r for r, objs in GENERATOR_RECEPTACLE_OBJECTS.items() if o in objs) for o in OBJECTS}


class UnknownClassError(ValueError):
    """A class name that is not in the vocabulary (usually a typo or a wrong case)."""


def check_class(name: str) -> str:
    """Return ``name`` if it is a known class; otherwise raise with the closest known names."""
    if isinstance(name, str) and name in _KNOWN:
        return name
    text = str(name)
    # Match case-insensitively: 'fridge' should suggest 'Fridge' first.
    close = difflib.get_close_matches(text.lower(), list(_BY_LOWER), n=3, cutoff=0.6)
    hint = f"; did you mean {', '.join(_BY_LOWER[c] for c in close)}?" if close else ""
    raise UnknownClassError(f"unknown object class {text!r}{hint}")


def allowed_receptacles(obj: str) -> frozenset:
    """Receptacle classes ALFRED allows ``obj`` to be put in (empty for a non-placeable class)."""
    return _ALLOWED[check_class(obj)]


def can_place(obj: str, receptacle: str, generator: bool = False) -> bool:
    """Whether ALFRED allows putting ``obj`` in/on ``receptacle``; unknown names raise.
    ``generator=True`` asks its task generator's table only (where scenes and goals put things)."""
    check_class(receptacle)
    return receptacle in (_GENERATED[check_class(obj)] if generator else allowed_receptacles(obj))


# -- how classes are said in English ------------------------------------------------------------
_NATURAL = json.loads((Path(__file__).parent / "data" / "natural_names.json").read_text())
_IN = frozenset(_NATURAL["in"])


def natural_name(cls: str) -> str:
    """'CounterTop' -> 'counter', 'AlarmClock' -> 'alarm clock'."""
    if cls in _NATURAL["names"]:
        return _NATURAL["names"][cls]
    return re.sub(r"(?<=[a-z])(?=[A-Z])", " ", cls).lower()


def same_word(cls: str) -> Tuple[str, ...]:
    """The other classes of ``cls``'s role (object or receptacle) that English names by the same
    head noun: a butter knife is a knife, a side table a table, a desk lamp a lamp. What a person
    calls "the knife" may be either, so an agent that finds no Knife may look for a ButterKnife.
    Sliced pieces and a sink's basin are parts of one thing, not other senses of a word."""
    if cls not in _KNOWN or "Sliced" in cls or cls.endswith("Basin"):
        return ()
    head, role = natural_name(cls).split()[-1], cls in PICKUPABLE
    return tuple(c for c in OBJECTS if c != cls and "Sliced" not in c and not c.endswith("Basin")
                 and (c in PICKUPABLE) == role and natural_name(c).split()[-1] == head)


def preposition(receptacle: str) -> str:
    """'in' for containers one puts things into, 'on' for surfaces."""
    return "in" if receptacle in _IN else "on"


def with_article(phrase: str) -> str:
    return ("an " if phrase[0].lower() in "aeiou" else "a ") + phrase


# The landmark lists the collocation prompt is asked with, smallest first: the semantic search's
# 24 landmarks, then every receptacle (for ordering containers to open).  A caller asks the
# smallest list that covers its names and keeps its own, so every query of a run hits one of
# two cached prompts instead of a new prompt per subset.
COLLOCATION_LISTS: Mapping[str, Tuple[str, ...]] = MappingProxyType({
    "alfred": LANDMARKS, "receptacles": LANDMARKS + tuple(r for r in RECEPTACLES if r not in LANDMARKS)})


def collocation_list(names) -> Tuple[str, ...]:
    """The smallest of :data:`COLLOCATION_LISTS` holding every name, else the names themselves."""
    names = tuple(names)
    for listed in COLLOCATION_LISTS.values():
        if set(names) <= set(listed):
            return listed
    return names
