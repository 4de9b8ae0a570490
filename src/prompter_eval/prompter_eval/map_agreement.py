"""``prompter-map-agreement``: how far the map made from the network's depth is from the map
the simulator's depth makes, cell by cell, along the robot's own paths.

For each episode the gt-vision policy runs it once (oracle plan); every frame it sees goes to
a reference map from the simulator's depth and to maps from the network's depth under the
semantic map's options that ``vision=learned`` brings, one at a time and all together (and
the near-obstacle cut on the simulator's depth, to show what the cut alone leaves out).
Printed per map, as the mean over episodes of:

- false obstacles: cells the map calls obstacle that the reference saw free;
- missed obstacles: cells the map calls free that the reference saw as obstacle;
- traversable kept: the reference's traversable cells (free, explored, outside the robot's
  inflated radius) that the map also lets the robot through.

Cells count only where both maps have seen them.
"""
from __future__ import annotations

import argparse
import sys
from typing import Dict, List

import numpy as np

from prompter_common.camera import quaternion_to_rotation
from prompter_mapping.semantic_map import SemanticMap

from prompter_controller import navigation as NAV
from .vision_map import learned_map_options


def variants(options: Dict[str, float]) -> Dict[str, tuple]:
    """name -> (depth source, map options), from ``vision=learned``'s map options."""
    band = {"floor_height": options["floor_height"]}
    clear, near = options["floor_clearing"], options["obstacle_max_depth"]
    return {f"network depth, floor band {band['floor_height']:g} m": ("network", band),
            f"+ floor clearing {clear:g}": ("network", {**band, "floor_clearing": clear}),
            f"+ obstacles nearer than {near:g} m": ("network", {**band, "obstacle_max_depth": near}),
            "both: as vision=learned maps": ("network", options),
            f"simulator depth, obstacles nearer than {near:g} m": ("simulator", {"obstacle_max_depth": near})}


def agreement(ref: SemanticMap, m: SemanticMap, radius: float) -> np.ndarray:
    """(false obstacles, missed obstacles, traversable kept) of ``m`` against ``ref``."""
    both = ref.explored & m.explored
    free, obstacle = both & ~ref.obstacles, both & ref.obstacles
    passable = lambda x: x.explored & ~NAV.inflate(x.obstacles, radius, x.resolution)  # noqa: E731
    ref_pass = passable(ref)
    return np.array([(m.obstacles & free).sum() / max(1, free.sum()),
                     (~m.obstacles & obstacle).sum() / max(1, obstacle.sum()),
                     (passable(m) & ref_pass).sum() / max(1, ref_pass.sum())])


def episode_agreement(world, scene, perceiver, profile, collocation, table: Dict[str, tuple]) -> Dict[str, np.ndarray]:
    from .inprocess import run
    from prompter_controller.policy import PolicyParams
    h = profile.camera.height
    ref = SemanticMap(camera_height=h, grow=False)
    maps = {name: (src, SemanticMap(camera_height=h, grow=False, **opts)) for name, (src, opts) in table.items()}

    def see(obs):
        position, q = obs.camera_pose
        rotation = quaternion_to_rotation(q)
        learned, _, _ = perceiver(obs.rgb, rotation)
        ref.update(obs.depth, None, {}, position, rotation, world.intrinsics)
        for src, m in maps.values():
            m.update(learned if src == "network" else obs.depth, None, {}, position, rotation, world.intrinsics)

    see(world.reset(scene))     # the first frame: run() resets the world again, to the same state
    run(scene, profile, PolicyParams(), world=world, collocation=collocation,
        trace=lambda _step, _decision, result: see(result.observation))
    return {name: agreement(ref, m, profile.base.radius) for name, (_src, m) in maps.items()}


def main(argv: List[str] = None) -> int:
    from prompter_common.profile import ProfileError, load_profile
    from prompter_perception.vision.model import ModelError, Perceiver
    from prompter_sim_bridge import episodes
    from prompter_sim_bridge.world.world import World
    from tqdm import tqdm

    from . import episode_args as EA
    from .inprocess import default_collocation

    ap = argparse.ArgumentParser(prog="prompter-map-agreement", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    EA.add_episode_args(ap, count=12)
    ap.add_argument("--stride", type=int, default=1, help="of those, every k-th")
    ap.add_argument("--weights", default=None, help="default: the shipped weights")
    ap.add_argument("--profile", default="alfred_agent")
    a = ap.parse_args(argv)
    try:
        profile = load_profile(a.profile)
        source = EA.source(a)
        ids = EA.episode_ids(a, source)[::max(1, a.stride)]
        perceiver = Perceiver(profile, a.weights)
    except (ProfileError, episodes.EpisodeError, ModelError, OSError) as e:
        print(f"prompter-map-agreement: {e}", file=sys.stderr)
        return 2
    table = variants(learned_map_options())
    world, collocation, rows = World(profile), default_collocation(), {name: [] for name in table}
    try:
        for eid in tqdm(ids, desc="episodes", file=sys.stderr):
            for name, v in episode_agreement(world, source.load(eid), perceiver, profile, collocation, table).items():
                rows[name].append(v)
    finally:
        world.close()
    print(f"{len(ids)} episodes; against the simulator depth's map, mean over episodes:")
    print("| map | false obstacles | missed obstacles | traversable kept |")
    print("| --- | --- | --- | --- |")
    for name, v in rows.items():
        f, m, k = np.mean(v, axis=0) * 100
        print(f"| {name} | {f:.1f}% | {m:.1f}% | {k:.1f}% |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
