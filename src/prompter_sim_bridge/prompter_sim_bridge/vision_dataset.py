"""``prompter-vision-dataset``: frames rendered by the simulator, with their ground truth, for
training and measuring learned vision.

Each frame is an RGB image with the metric depth, the instance ids and each pixel's class
(0 = floor, walls, nothing; k = 1 + the class's index in ``vocabulary.OBJECTS``). Half the
frames are taken from a random free pose in a random room ("roam"), half from a pose facing
an object or receptacle at interaction distance ("near"): what the agent sees while it
searches, and what it sees when it acts. Openable receptacles are opened and lamps switched
on at random, so the model also learns open fridges and lit lamps; with ``--sliced P`` each
sliceable object is cut into its pieces with chance P (and every other near frame of a scene
with pieces faces one), so it learns the pieces a robot must pick up after slicing.

Written shard by shard (``frames-00000.npz``, ``index.jsonl``) as it goes: an interrupted run
keeps every finished shard, and ``--resume`` goes on after the last one.
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import os
import sys
from pathlib import Path
from typing import Iterator, List, Optional

import numpy as np
from matplotlib.path import Path as Polygon
from tqdm import tqdm

from prompter_common import vocabulary as V
from prompter_common.profile import ProfileError, load_profile

from .episodes import EpisodeError, ProceduralSource, make_source
from .world import procedural
from .world.rules import pieces_of
from .world.scene import Scene
from .world.world import World

CLASS_INDEX = {c: i + 1 for i, c in enumerate(V.OBJECTS)}   # 0 = no object
SHARD = 200                      # frames per file
NEAR_M = (0.5, 1.6)              # distance from a target for the "near" frames, m
TRIES = 60                       # pose samples before a scene gives up on a frame


def class_image(instances: np.ndarray, labels: dict) -> np.ndarray:
    """Per-pixel class index (uint8) from instance ids and their class names."""
    lut = np.zeros(int(instances.max()) + 1, dtype=np.uint8)
    for iid, cls in labels.items():
        if iid < len(lut):
            lut[iid] = CLASS_INDEX[cls]
    return lut[instances]


def scene_ids(source: str, split: str, count: int, alfred_root: str) -> List[str]:
    """Scenes to render: ALFRED trajectories of a split (one per trajectory, not per annotation),
    or procedural rooms and houses named by seed."""
    if source == "procedural":
        # seeds from an offset per split, so "train" and "valid" never share a layout
        base = {"train": 0, "valid": 100000}.get(split)
        if base is None:
            raise EpisodeError(f"procedural vision splits are train and valid, not {split!r}")
        kinds = procedural.ROOM_TYPES + ("House",)
        return [f"procedural/{kinds[k % len(kinds)]}/{base + k // len(kinds)}" for k in range(count)]
    ids = make_source("alfred", alfred_root).ids(split)
    trajectories, seen = [], set()
    for eid in ids:
        traj = eid.rsplit(":", 1)[0]
        if traj not in seen:
            seen.add(traj)
            trajectories.append(eid)
    if count and count < len(trajectories):
        # evenly spaced over the split, which lists the trajectories task by task
        trajectories = [trajectories[int(i)] for i in np.linspace(0, len(trajectories) - 1, count)]
    # grouped by floor plan (the task name ends with its number): its grid is read once
    return sorted(trajectories, key=lambda eid: int(eid.split("/")[0].rsplit("-", 1)[1]))


def _vary(scene: Scene, rng: np.random.Generator, sliced: float = 0.0) -> Scene:
    scene = copy.deepcopy(scene)
    for r in scene.receptacles:
        if r.cls in V.OPENABLE and rng.random() < 0.35:
            r.is_open = True
        if r.cls in V.TOGGLEABLE and rng.random() < 0.3:
            r.is_on = True
    for o in scene.objects:
        if o.cls in V.LIGHT_SOURCES and rng.random() < 0.5:
            o.is_on = True
    if sliced:   # drawn after the rest, so that sliced=0 renders what it always did
        for o in [o for o in scene.objects if o.cls in V.SLICEABLE and not o.sliced]:
            pieces = pieces_of(o)
            # an egg "slices" into EggCracked, which no task asks for and the map does not know
            if pieces[0].cls in CLASS_INDEX and rng.random() < sliced:
                scene.objects.remove(o)
                scene.objects.extend(pieces)
    return scene


def _free_point(world: World, rooms, rng) -> Optional[tuple]:
    for _ in range(TRIES):
        room = rooms[rng.integers(len(rooms))]
        xs, ys = zip(*room.polygon)
        x, y = rng.uniform(min(xs), max(xs)), rng.uniform(min(ys), max(ys))
        if Polygon(room.polygon).contains_point((x, y)) and not world.collision_at(x, y):
            return x, y
    return None


def _horizons(profile) -> np.ndarray:
    c = profile.camera
    return np.arange(c.horizon_min_deg, c.horizon_max_deg + 1e-6, c.horizon_step_deg)


def frames(world: World, scene: Scene, n: int, rng: np.random.Generator, sliced: float = 0.0) -> Iterator[dict]:
    """``n`` frames of one scene, alternating roam and near poses."""
    scene = _vary(scene, rng, sliced)
    world.reset(scene)
    rooms = [r for r in scene.rooms if len(r.polygon) >= 3]
    things = [(o.x, o.y, o.z) for o in scene.objects] + [(r.x, r.y, r.z + 0.5) for r in scene.receptacles]
    pieces = [(o.x, o.y, o.z) for o in scene.objects if o.sliced]   # few among the things: every other near frame
    horizons, cam_h = _horizons(world.profile), world.profile.camera.height
    for k in range(n):
        near = k % 2 == 1 and things
        aim = pieces if pieces and k % 4 == 3 else things
        for _ in range(TRIES):
            if near:
                tx, ty, tz = aim[rng.integers(len(aim))]
                d, a = rng.uniform(*NEAR_M), rng.uniform(0, 2 * math.pi)
                x, y = tx + d * math.cos(a), ty + d * math.sin(a)
                if not any(Polygon(r.polygon).contains_point((x, y)) for r in rooms) or world.collision_at(x, y):
                    continue
                yaw = math.atan2(ty - y, tx - x) + rng.normal(0, 0.25)
                look = math.degrees(math.atan2(cam_h - tz, d))
                horizon = float(horizons[np.argmin(np.abs(horizons - look))])
            else:
                point = _free_point(world, rooms, rng)
                if point is None:
                    break
                (x, y), yaw = point, rng.uniform(-math.pi, math.pi)
                horizon = float(rng.choice(horizons))
            obs = world.teleport(x, y, yaw, horizon)
            if obs is not None:
                yield {"obs": obs, "kind": "near" if near else "roam"}
                break


def _write(out: Path, shard: int, batch: List[dict]) -> None:
    tmp = out / f".frames-{shard:05d}.npz"
    with open(tmp, "wb") as f:
        np.savez_compressed(f, rgb=np.stack([b["rgb"] for b in batch]),
                            depth=np.stack([b["depth"] for b in batch]).astype(np.float16),
                            classes=np.stack([b["classes"] for b in batch]),
                            instances=np.stack([b["instances"] for b in batch]).astype(np.int16))
    os.replace(tmp, out / f"frames-{shard:05d}.npz")
    with open(out / "index.jsonl", "a") as f:
        for i, b in enumerate(batch):
            f.write(json.dumps({"shard": shard, "i": i, **b["meta"]}) + "\n")


def build(out: Path, scenes: List[str], source, profile, per_scene: int, seed: int, resume: bool = False,
          progress: bool = True, meta: Optional[dict] = None, sliced: float = 0.0) -> int:
    """Render ``per_scene`` frames of each scene into ``out`` (with ``meta`` as its meta.json);
    returns the number of frames."""
    out.mkdir(parents=True, exist_ok=True)
    done = sorted(out.glob("frames-*.npz"))
    if done and not resume:   # before meta.json is touched
        raise FileExistsError(f"{out} already holds frames; pass --resume to go on, or name another folder")
    if meta is not None:
        (out / "meta.json").write_text(json.dumps(meta, indent=1))
    start_scene = 0
    shard = 0
    if done:  # the index says which scene each finished frame came from
        index = out / "index.jsonl"
        lines = [json.loads(l) for l in index.read_text().splitlines() if l.strip()] if index.is_file() else []
        listed = {m["shard"] for m in lines}
        for p in done:   # a shard cut off before its index lines were written is rendered again
            if int(p.stem.split("-")[1]) not in listed:
                p.unlink()
        kept = {int(p.stem.split("-")[1]) for p in done if p.exists()}
        lines = [m for m in lines if m["shard"] in kept]
        index.write_text("".join(json.dumps(m) + "\n" for m in lines))
        start_scene = max((m["scene_index"] for m in lines), default=-1) + 1
        shard = max(kept, default=-1) + 1
    world = World(profile)
    batch, total = [], 0
    try:
        for si in tqdm(range(start_scene, len(scenes)), desc="scenes", disable=not progress):
            rng = np.random.default_rng([seed, si])
            try:
                scene = source.load(scenes[si])
            except EpisodeError as e:
                print(f"skipped {scenes[si]}: {e}", file=sys.stderr)
                continue
            for f in frames(world, scene, per_scene, rng, sliced):
                o = f["obs"]
                batch.append({"rgb": o.rgb, "depth": o.depth, "instances": o.instances,
                              "classes": class_image(o.instances, o.labels),
                              "meta": {"scene": scenes[si], "scene_index": si, "kind": f["kind"],
                                       "pose": [round(v, 3) for v in o.agent_pose], "horizon": o.horizon_deg}})
            # shards end on a scene boundary, so a resumed run restarts at a whole scene
            if len(batch) >= SHARD or si == len(scenes) - 1:
                _write(out, shard, batch)
                shard, total, batch = shard + 1, total + len(batch), []
        if batch:
            _write(out, shard, batch)
            total += len(batch)
    finally:
        world.close()
    return total


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="prompter-vision-dataset", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenes", choices=("procedural", "alfred"), default="procedural")
    parser.add_argument("--alfred-root", default="")
    parser.add_argument("--split", default="train",
                        help="alfred: train or valid_seen; procedural: train or valid (disjoint seeds)")
    parser.add_argument("--count", type=int, default=0, help="scenes (alfred: trajectories, evenly spaced over the split; 0 = all)")
    parser.add_argument("--frames-per-scene", type=int, default=8)
    parser.add_argument("--profile", default="alfred_agent")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sliced", type=float, default=0.0,
                        help="chance that each sliceable object is cut into its pieces (0-1; default 0)")
    parser.add_argument("--out", required=True, help="a folder for the shards")
    parser.add_argument("--resume", action="store_true", help="go on after the last finished shard")
    args = parser.parse_args(argv)
    if args.scenes == "alfred" and args.split not in ("train", "valid_seen", "valid_unseen"):
        parser.error(f"alfred splits are train, valid_seen, valid_unseen, not {args.split!r}")
    if not 0.0 <= args.sliced <= 1.0:
        parser.error(f"--sliced is a chance between 0 and 1, not {args.sliced}")
    if args.scenes == "procedural" and not args.count:
        parser.error("procedural scenes need --count")
    try:
        profile = load_profile(args.profile)
        scenes = scene_ids(args.scenes, args.split, args.count, args.alfred_root)
        source = ProceduralSource() if args.scenes == "procedural" else make_source("alfred", args.alfred_root)
        meta = {"classes": ["nothing"] + list(V.OBJECTS), "profile": profile.name, "scenes": args.scenes,
                "split": args.split, "frames_per_scene": args.frames_per_scene, "seed": args.seed,
                "sliced": args.sliced, "width": profile.camera.width, "height": profile.camera.height_px}
        n = build(Path(args.out), scenes, source, profile, args.frames_per_scene, args.seed, args.resume, meta=meta,
                  sliced=args.sliced)
    except (EpisodeError, ProfileError, FileExistsError) as e:
        print(f"prompter-vision-dataset: {e}", file=sys.stderr)
        return 2
    print(f"frames: {n} from {len(scenes)} scenes in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
