"""``prompter-vision-map``: what the learned depth does to the semantic map, as a picture.

The robot looks around once from an episode's start (four quarter turns at the start's
horizon, then four more two tilt steps lower); the same frames build one map from the
simulator's depth, one from the network's depth for each floor band given, and one as
``vision=learned`` maps it (its floor band, floor clearing and near obstacles). Obstacles are
dark, free floor grey; each panel says how much free floor its map holds. The maps are the
semantic map's own (the mapping core), so a change to the network or to the map's parameters
shows here first.
"""
from __future__ import annotations

import argparse
import sys
from typing import Dict, List, Sequence

import numpy as np

from prompter_common.camera import quaternion_to_rotation
from prompter_mapping.semantic_map import SemanticMap

LOOK_AROUND = ["RotateLeft"] * 4 + ["LookDown", "LookDown"] + ["RotateLeft"] * 4


LEARNED_PANEL = "learned depth, as vision=learned maps it"


def learned_map_options() -> Dict[str, float]:
    """The semantic map's parameters that ``vision=learned`` brings with it."""
    from prompter_common.switches import IMPLIES
    from .inprocess import MAP_SWITCHES
    return {k: float(v) for k, v in IMPLIES[("vision", "learned")].items() if k in MAP_SWITCHES}


def look_around_maps(world, scene, perceiver, floor_heights: Sequence[float]):
    """Maps of one look around, ``simulator depth``, one per learned-depth floor band and
    one as ``vision=learned`` maps it, and the robot's (x, y)."""
    obs = world.reset(scene)
    start = obs.agent_pose[:2]
    h = world.profile.camera.height
    maps = {"simulator depth": SemanticMap(camera_height=h)}
    for f in floor_heights:
        maps[f"learned depth, floor below {f:g} m"] = SemanticMap(camera_height=h, floor_height=f)
    maps[LEARNED_PANEL] = SemanticMap(camera_height=h, **learned_map_options())
    for action in LOOK_AROUND + [None]:
        position, q = obs.camera_pose
        rotation = quaternion_to_rotation(q)
        learned, _, _ = perceiver(obs.rgb, rotation)
        for name, m in maps.items():
            m.update(obs.depth if name == "simulator depth" else learned, None, {}, position, rotation,
                     world.intrinsics)
        if action is None:
            break
        obs = world.step(action, None).observation
    return maps, start


def free_floor_m2(m: SemanticMap) -> float:
    return float((m.explored & ~m.obstacles).sum() * m.resolution ** 2)


def draw(maps: Dict[str, SemanticMap], robot_xy, title: str, path, half_width_m: float = 5.0):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(maps), figsize=(5 * len(maps), 5.4), squeeze=False)
    for ax, (name, m) in zip(axes[0], maps.items()):
        img = np.ones(m.obstacles.shape + (3,))
        img[m.explored] = (0.85, 0.87, 0.9)
        img[m.obstacles] = (0.2, 0.2, 0.25)
        side = m.size * m.resolution
        ax.imshow(img, origin="lower", extent=[m.origin[0], m.origin[0] + side, m.origin[1], m.origin[1] + side])
        ax.plot(*robot_xy, "o", color="tab:red")
        ax.set_title(f"{name}\nfree floor {free_floor_m2(m):.1f} m²", fontsize=11)
        ax.set_xlim(robot_xy[0] - half_width_m, robot_xy[0] + half_width_m)
        ax.set_ylim(robot_xy[1] - half_width_m, robot_xy[1] + half_width_m)
        ax.set_xlabel("x (m, map)")
    axes[0][0].set_ylabel("y (m, map)")
    fig.suptitle(title)
    fig.tight_layout(rect=[0, 0, 1, 0.92])
    fig.savefig(path, dpi=80)
    plt.close(fig)


def picture_args(prog: str, doc: str, out: str) -> argparse.ArgumentParser:
    """The arguments every one-episode picture of the learned vision takes."""
    from . import episode_args as EA
    ap = argparse.ArgumentParser(prog=prog, description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episode", required=True, help="an episode id (prompter-sim-episodes lists them)")
    EA.add_scene_args(ap)
    ap.add_argument("--weights", default=None, help="default: the shipped weights")
    ap.add_argument("--profile", default="alfred_agent")
    ap.add_argument("--out", default=out)
    return ap


def picture_inputs(a, prog: str):
    """(profile, scene, perceiver) of parsed ``picture_args``; None after a one-line error."""
    from prompter_common.profile import ProfileError, load_profile
    from prompter_perception.vision.model import ModelError, Perceiver
    from prompter_sim_bridge import episodes

    from . import episode_args as EA
    try:
        profile = load_profile(a.profile)
        source = EA.source(a)
        return profile, source.load(a.episode), Perceiver(profile, a.weights)
    except (ProfileError, episodes.EpisodeError, ModelError) as e:
        print(f"{prog}: {e}", file=sys.stderr)
        return None


def main(argv: List[str] = None) -> int:
    from prompter_sim_bridge.world.world import World

    ap = picture_args("prompter-vision-map", __doc__, "vision_map.png")
    ap.add_argument("--floor-height", type=float, nargs="+", default=[0.05, 0.25],
                    help="the map's floor band for the learned-depth maps, m (one panel each)")
    a = ap.parse_args(argv)
    inputs = picture_inputs(a, "prompter-vision-map")
    if inputs is None:
        return 2
    profile, scene, perceiver = inputs
    world = World(profile)
    try:
        maps, start = look_around_maps(world, scene, perceiver, a.floor_height)
    finally:
        world.close()
    draw(maps, start, f"One look around from the start of {a.episode.split('/')[0]}: obstacles dark, free floor grey",
         a.out)
    for name, m in maps.items():
        print(f"{name}: free floor {free_floor_m2(m):.1f} m²")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
