"""``prompter-depth-frame``: one camera frame's depth three ways, as a picture: the simulator's
truth, the modelled depth camera (``depth=sensor``; its holes marked) and the network's
estimate from RGB (``depth=learned``), each panel with its error against the truth.
"""
from __future__ import annotations

import sys
from typing import List

import numpy as np

from prompter_common.camera import quaternion_to_rotation


def abs_rel(depth: np.ndarray, truth: np.ndarray) -> float:
    """AbsRel, mean |depth - truth| / truth, over the pixels with a reading."""
    ok = np.isfinite(depth) & (depth > 0) & (truth > 0)
    return float(np.mean(np.abs(depth[ok] - truth[ok]) / truth[ok]))


def draw(rgb, panels, title: str, path, max_m: float = 5.0):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 1 + len(panels), figsize=(4.2 * (1 + len(panels)), 4.6))
    axes[0].imshow(rgb)
    axes[0].set_title("colour")
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad((1.0, 0.0, 1.0))                    # no return: magenta
    for ax, (name, depth) in zip(axes[1:], panels):
        im = ax.imshow(np.ma.masked_invalid(depth), cmap=cmap, vmin=0.0, vmax=max_m)
        ax.set_title(name, fontsize=10)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(im, ax=list(axes[1:]), fraction=0.02, pad=0.01, label="depth, m (magenta: no return)")
    fig.suptitle(title)
    fig.savefig(path, dpi=80, bbox_inches="tight")
    plt.close(fig)


def main(argv: List[str] = None) -> int:
    from prompter_sim_bridge.world.depth_sensor import DepthSensor
    from prompter_sim_bridge.world.world import World

    from .vision_map import picture_args, picture_inputs
    ap = picture_args("prompter-depth-frame", __doc__, "depth_frame.png")
    ap.add_argument("--actions", default="", help="comma-separated actions before the frame (e.g. LookDown)")
    a = ap.parse_args(argv)
    inputs = picture_inputs(a, "prompter-depth-frame")
    if inputs is None:
        return 2
    profile, scene, perceiver = inputs
    world = World(profile, depth_sensor=DepthSensor())
    try:
        obs = world.reset(scene)
        for action in filter(None, a.actions.split(",")):
            obs = world.step(action.strip()).observation
    finally:
        world.close()
    learned, _, _ = perceiver(obs.rgb, quaternion_to_rotation(obs.camera_pose[1]))
    holes = float(np.mean(~np.isfinite(obs.sensor_depth)))
    panels = [("simulator (truth)", obs.depth),
              (f"depth camera (D435 model)\nAbsRel {abs_rel(obs.sensor_depth, obs.depth):.3f}, "
               f"{100 * holes:.0f}% no return", obs.sensor_depth),
              (f"network from RGB\nAbsRel {abs_rel(learned, obs.depth):.3f}", learned)]
    draw(obs.rgb, panels, a.episode.split("/")[0], a.out)
    for name, _ in panels[1:]:
        print(name)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
