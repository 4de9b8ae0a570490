"""The episode arguments every evaluation command shares: where scenes come from, which set, how
many, or a file of ids; and the ``--set`` switches. One parser, so ``--alfred-root`` means the
same everywhere and a bad value gets the same one-line error."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import List, Optional

from prompter_sim_bridge import episodes


def add_scene_args(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--scenes", choices=episodes.SOURCES, default=None,
                    help="default: alfred when --alfred-root is given, else procedural")
    ap.add_argument("--alfred-root", default="", help="an ALFRED download (json_2.1.0/, splits/, layouts/)")


def add_episode_args(ap: argparse.ArgumentParser, count: Optional[int] = None) -> None:
    """--scenes, --alfred-root, --split, --episodes (default ``count``: all), --ids."""
    add_scene_args(ap)
    ap.add_argument("--split", default=None, help="episode set: an ALFRED split (default valid_seen), "
                                                  "or procedural rooms (default) | houses")
    ap.add_argument("--episodes", type=int, default=count, help="the first N episodes of the set, in its order")
    ap.add_argument("--ids", default=None, help="a file of episode ids, one per line (instead of --episodes)")


def add_set_arg(ap: argparse.ArgumentParser) -> None:
    from prompter_common.switches import SWITCHES
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help=f"a run-level switch (README): {', '.join(SWITCHES)}")


def scenes(args) -> str:
    return args.scenes or ("alfred" if args.alfred_root else "procedural")


def split(args) -> str:
    return args.split or ("valid_seen" if scenes(args) == "alfred" else "rooms")


def source(args):
    """The scene source the arguments name; EpisodeError says what is wrong."""
    return episodes.make_source(scenes(args), args.alfred_root or None)


def episode_ids(args, src=None) -> List[str]:
    """The ids of the run: the --ids file's, or the first --episodes of --split. OSError for an
    unreadable --ids file, EpisodeError for an unknown set."""
    if args.ids:
        return [t.strip() for t in Path(args.ids).read_text().splitlines() if t.strip()]
    return episodes.episode_ids(src or source(args), split(args), args.episodes)
