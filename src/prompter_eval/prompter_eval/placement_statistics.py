"""prompter-placement-statistics: how often training scenes have each object on each receptacle.

The table behind ``search=statistics`` (``prompter_controller/data/placement_statistics.json``):
for every pickupable object of a scene, the class of the fixed receptacle it rests on or in (an
apple on a plate on the counter counts for the counter), counted over

- ALFRED ``train``'s initial placements, one annotation per trajectory (they share the scene),
  every ``--every``-th trajectory in the split's order;
- procedural houses ``procedural/House/<seed>`` for ``--houses`` seeds from 100000, far from
  the seeds of every evaluation set.

This is what FILM's learned semantic policy knows and the paper's table 4 compares with: where
things were in the scenes it trained on.  No valid_seen scene is read.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Dict, Iterable

from prompter_common import vocabulary as V

from prompter_controller.semantic_search import STATISTICS as OUT

HOUSE_SEED0 = 100000


def count_scene(scene, counts: Dict[str, Counter]) -> None:
    for o in scene.objects:
        if o.cls in V.PICKUPABLE:
            place = scene.resting_place(o)          # an apple on a plate on the counter: the counter
            if place is not None:
                counts[o.cls][place.cls] += 1


def statistics(scenes: Iterable, progress=None) -> Dict[str, Dict[str, int]]:
    counts: Dict[str, Counter] = defaultdict(Counter)
    for scene in scenes:
        count_scene(scene, counts)
        if progress:
            progress()
    return {o: dict(sorted(c.items())) for o, c in sorted(counts.items())}


def alfred_scenes(root: str, every: int):
    from prompter_sim_bridge.alfred.source import AlfredSource
    src, seen = AlfredSource(root), set()
    for eid in src.ids("train"):
        trial = eid.rsplit(":", 1)[0]
        if trial not in seen:
            seen.add(trial)
            if (len(seen) - 1) % every == 0:
                yield src.load(eid)


def house_scenes(n: int):
    from prompter_sim_bridge.world import house
    for k in range(n):
        yield house.generate_house(HOUSE_SEED0 + k)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-placement-statistics", description=__doc__.split("\n\n")[0])
    ap.add_argument("--alfred-root", default="../shared/alfred", help="ALFRED data ('' to count houses only)")
    ap.add_argument("--every", type=int, default=5, help="every N-th train trajectory (default 5)")
    ap.add_argument("--houses", type=int, default=500, help="procedural houses to count (default 500)")
    ap.add_argument("--out", default=str(OUT), help="JSON to write (default: the shipped table)")
    a = ap.parse_args(argv)
    if a.every < 1 or a.houses < 0:
        print("prompter-placement-statistics: --every must be at least 1 and --houses at least 0", file=sys.stderr)
        return 2
    root = Path(a.alfred_root) if a.alfred_root else None
    if root is not None and not (root / "json_2.1.0").is_dir():
        print(f"prompter-placement-statistics: no ALFRED data at {root} (json_2.1.0/ missing)", file=sys.stderr)
        return 2
    from tqdm import tqdm
    t0 = time.perf_counter()
    parts = {}
    if root is not None:
        with tqdm(desc="ALFRED train", unit="scene", file=sys.stderr) as bar:
            parts["alfred_train"] = statistics(alfred_scenes(str(root), a.every), bar.update)
    with tqdm(total=a.houses, desc="houses", unit="scene", file=sys.stderr) as bar:
        parts["procedural_houses"] = statistics(house_scenes(a.houses), bar.update)
    total: Dict[str, Counter] = defaultdict(Counter)
    for part in parts.values():
        for o, row in part.items():
            total[o].update(row)
    out = {"counts": {o: dict(sorted(c.items())) for o, c in sorted(total.items())}, "parts": parts,
           "provenance": {"command": "prompter-placement-statistics " + " ".join(argv or sys.argv[1:]),
                          "alfred_every": a.every if root is not None else None, "houses": a.houses,
                          "house_seeds": [HOUSE_SEED0, HOUSE_SEED0 + a.houses - 1] if a.houses else [],
                          "seconds": round(time.perf_counter() - t0, 1)}}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=0, sort_keys=False) + "\n")
    n = sum(sum(r.values()) for r in out["counts"].values())
    print(f"{n} placements of {len(out['counts'])} classes -> {a.out} ({out['provenance']['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
