"""``prompter-sim-show --episode ID --out FILE.png``: the scene from above, and what the robot sees.

Left: walls (solid blocks filled: dark as tall as a wall, light low), receptacles (footprints,
labelled), objects (dots, labelled; hollow when inside a closed container) and the start pose.
Right: the first camera frame at the start pose.
"""
from __future__ import annotations

import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon, Rectangle  # noqa: E402

from prompter_common.profile import load_profile  # noqa: E402

from . import episodes  # noqa: E402
from .world import builder  # noqa: E402
from .world.world import World  # noqa: E402

BLOCK = 0.12               # a wall thicker than this is drawn as the box it is, m


def footprint(r):
    sx, sy, _ = builder.recep_size(r)
    c, s = math.cos(r.yaw), math.sin(r.yaw)
    return [(r.x + c * u - s * v, r.y + s * u + c * v) for u, v in
            ((sx / 2, sy / 2), (-sx / 2, sy / 2), (-sx / 2, -sy / 2), (sx / 2, -sy / 2))]


def draw_scene(ax, scene):
    for w in scene.walls:
        if w.thickness > BLOCK:  # a solid block (ALFRED's unexplained furniture): its footprint
            for (cx, cy, _), (hx, hy, _) in builder._wall_panels(w):
                ax.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, facecolor="0.35" if w.height > 1.5
                                       else "0.65", edgecolor="0.2", lw=0.5))
            continue
        ax.plot([w.x0, w.x1], [w.y0, w.y1], color="0.2", lw=2.5, solid_capstyle="butt")
        length = math.hypot(w.x1 - w.x0, w.y1 - w.y0) or 1.0
        for at, width in w.doorways:  # doorways drawn as gaps in white over the wall
            t0, t1 = at / length, (at + width) / length
            ax.plot([w.x0 + (w.x1 - w.x0) * t0, w.x0 + (w.x1 - w.x0) * t1],
                    [w.y0 + (w.y1 - w.y0) * t0, w.y0 + (w.y1 - w.y0) * t1], color="white", lw=3.5)
    closed = {r.id for r in scene.receptacles if builder.recep_spec(r.cls).get("open") and not r.is_open}
    for r in scene.receptacles:
        rgb = builder.recep_spec(r.cls).get("rgb", (0.6, 0.6, 0.6))
        ax.add_patch(Polygon(footprint(r), closed=True, facecolor=rgb, edgecolor="0.1", alpha=0.75, lw=0.8))
        ax.text(r.x, r.y, r.cls, fontsize=6, ha="center", va="center")
    for o in scene.objects:
        hidden = o.parent in closed
        ax.plot(o.x, o.y, "o", ms=4, mfc="none" if hidden else "crimson", mec="crimson")
        ax.annotate(o.cls, (o.x, o.y), xytext=(3, 3), textcoords="offset points", fontsize=5, color="crimson")
    a = scene.agent
    ax.arrow(a.x, a.y, 0.4 * math.cos(a.yaw), 0.4 * math.sin(a.yaw), width=0.05, color="tab:blue")
    ax.text(a.x, a.y - 0.25, "start", color="tab:blue", fontsize=7, ha="center", va="top")
    ax.set_aspect("equal")
    ax.set_xlabel("map x (m)")
    ax.set_ylabel("map y (m)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="prompter-sim-show", description=__doc__)
    parser.add_argument("--episode", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--scenes", choices=episodes.SOURCES, default=None,
                        help="scene source (default: from the id)")
    parser.add_argument("--alfred-root", default=None)
    parser.add_argument("--profile", default="alfred_agent")
    args = parser.parse_args(argv)
    kind = args.scenes or ("procedural" if args.episode.startswith("procedural") else "alfred")
    try:
        scene = episodes.make_source(kind, args.alfred_root).load(args.episode)
    except episodes.EpisodeError as e:
        parser.error(str(e))
    world = World(load_profile(args.profile))
    obs = world.reset(scene)
    world.close()
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 6.5), gridspec_kw={"width_ratios": [1.3, 1]})
    draw_scene(left, scene)
    left.set_title(f"{args.episode}\n{scene.episode.instruction}"[:160], fontsize=9)
    right.imshow(obs.rgb)
    right.set_title(f"first frame (horizon {obs.horizon_deg:g} deg)", fontsize=9)
    right.axis("off")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")
    return 0
