"""Scene sources: an episode id -> the :class:`Scene` to load, and the ids of episode sets.

Procedural ids name their generator and seed:

- ``procedural/room/<task_type>/<seed>``: an episode in one furnished room of a type where
  ALFRED has that task (``procedural/room/pick_heat_then_place_in_recep/3``);
- ``procedural/house/<task_type>/<seed>``: an episode in a house of 3 to 6 rooms;
- ``procedural/<RoomType>/<seed>``, ``procedural/House/<seed>``: the scene alone, no task
  (pictures, benchmarks).

ALFRED ids are ``<task>/<trial>:<repeat_idx>`` as ALFRED's split file names them. The same id
always gives the same episode. Sets list ids in a fixed order, the task types
taking turns, so the first N of a set cover every type.
"""
from __future__ import annotations

from functools import lru_cache
from typing import List, Optional

from prompter_common import vocabulary as V

from . import tasks
from .errors import EpisodeError
from .world import house, procedural
from .world.scene import Scene

SOURCES = ("procedural", "alfred")
SETS = {"procedural": ("rooms", "houses"), "alfred": ("train", "valid_seen", "valid_unseen")}
KINDS = {"rooms": "room", "houses": "house"}


@lru_cache(maxsize=32)
def _episode(episode_id: str, kind: str, task_type: str, seed: int) -> tasks.Episode:
    maker = tasks.room_maker(task_type) if kind == "room" else tasks.house_maker
    return tasks.make_episode(episode_id, task_type, seed, maker)


def _seed(text: str) -> bool:
    """A seed is ASCII digits, 18 at most: str.isdigit() also takes '²', which int() refuses, and
    int() refuses more than 4300 digits; either raised past the id check, as a generator bug."""
    return text.isascii() and text.isdigit() and len(text) <= 18


class ProceduralSource:
    FORMS = (f"procedural/<room|house>/<{'|'.join(V.TASK_TYPES)}>/<seed> or "
             f"procedural/<{'|'.join(procedural.ROOM_TYPES + ('House',))}>/<seed>")

    def load(self, episode_id: str) -> Scene:
        return self.episode(episode_id).scene

    def episode(self, episode_id: str) -> tasks.Episode:
        parts = episode_id.split("/")
        if len(parts) == 4 and parts[0] == "procedural" and parts[1] in ("room", "house") \
                and parts[2] in V.TASK_TYPES and _seed(parts[3]):
            try:
                return _episode(episode_id, parts[1], parts[2], int(parts[3]))
            except RuntimeError as e:  # the generator found no solvable scene for this seed
                raise EpisodeError(str(e)) from None
        if len(parts) == 3 and parts[0] == "procedural" and parts[1] in procedural.ROOM_TYPES + ("House",) \
                and _seed(parts[2]):
            seed = int(parts[2])
            scene = house.generate_house(seed) if parts[1] == "House" else procedural.generate_room(seed, parts[1])
            scene.episode.id = episode_id
            return tasks.Episode(scene, None)
        raise EpisodeError(f"unknown episode id {episode_id!r}; procedural ids are {self.FORMS}")

    def ids(self, set_name: str = "rooms", count: int = 70) -> List[str]:
        if set_name not in KINDS:
            raise EpisodeError(f"unknown episode set {set_name!r}; procedural sets: {', '.join(SETS['procedural'])}")
        n = len(V.TASK_TYPES)
        return [f"procedural/{KINDS[set_name]}/{V.TASK_TYPES[k % n]}/{k // n}" for k in range(count)]


def make_source(kind: str, alfred_root: Optional[str] = None):
    """``procedural`` (embedded, needs no data) or ``alfred`` (ALFRED's episodes, rebuilt)."""
    if kind == "procedural":
        return ProceduralSource()
    if kind == "alfred":
        from .alfred.source import AlfredSource
        return AlfredSource(alfred_root)
    raise EpisodeError(f"unknown scene source {kind!r}; available: {', '.join(SOURCES)}")


def episode_ids(source, set_name: str, count: Optional[int] = None) -> List[str]:
    """The first ``count`` ids of a set in its listed order (ALFRED: the split file's order)."""
    if isinstance(source, ProceduralSource):
        return source.ids(set_name, 70 if count is None else count)
    ids = source.ids(set_name)
    return ids if count is None else ids[:count]
