"""A colour picture of the semantic map for reports: classes with a legend, obstacles dark,
explored light, unexplored white, and the robot, its goal and its path on top."""
from __future__ import annotations

import math

import numpy as np

UNEXPLORED, EXPLORED, OBSTACLE = (1.0, 1.0, 1.0), (0.86, 0.88, 0.90), (0.25, 0.25, 0.28)
LEGEND_ROWS = 30   # entries per legend column


def class_colours(names):
    """Distinct, stable colours: tab20, tab20b, tab20c, cycled (the order is the sorted class list)."""
    import matplotlib
    cmaps = [matplotlib.colormaps["tab20"], matplotlib.colormaps["tab20b"], matplotlib.colormaps["tab20c"]]
    pool = [c(i)[:3] for c in cmaps for i in range(20)]
    return {n: pool[k % len(pool)] for k, n in enumerate(names)}


def render_png(smap, path, robot_pose=None, goal=None, path_xy=None, margin_m: float = 1.0, min_evidence=0.2):
    """Write ``path``; the view is the explored part plus ``margin_m`` (the whole map if empty)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(7, 7), dpi=100)
    legend = [Patch(color=OBSTACLE, label="obstacle"), Patch(facecolor=EXPLORED, edgecolor="0.6", label="explored")]
    if smap.origin is not None:
        m = int(round(margin_m / smap.resolution))
        r0, r1, c0, c1 = smap.known_window(m) or (0, smap.size, 0, smap.size)
        img = np.empty((r1 - r0, c1 - c0, 3), np.float32)
        img[:] = UNEXPLORED
        img[smap.explored[r0:r1, c0:c1]] = EXPLORED
        img[smap.obstacles[r0:r1, c0:c1]] = OBSTACLE
        colours = class_colours(smap.classes())
        for cls in smap.classes():  # classes over obstacles: a fridge is both, the picture shows which
            sel = smap.layer(cls)[r0:r1, c0:c1] >= min_evidence
            if sel.any():
                img[sel] = colours[cls]
                legend.append(Patch(color=colours[cls], label=cls))
        x0, y0 = smap.cell_to_world(r0, c0)
        h = smap.resolution / 2
        ax.imshow(img, origin="lower", interpolation="nearest",
                  extent=(x0 - h, x0 - h + (c1 - c0) * smap.resolution, y0 - h, y0 - h + (r1 - r0) * smap.resolution))
    if path_xy is not None and len(path_xy):
        p = np.asarray(path_xy, float)
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:blue", lw=2, label="path")
    if goal is not None:
        ax.plot(goal[0], goal[1], marker="*", ms=16, color="gold", mec="k", ls="none", label="goal")
    if robot_pose is not None:
        x, y, yaw = robot_pose
        ax.arrow(x, y, 0.35 * math.cos(yaw), 0.35 * math.sin(yaw), width=0.06, head_width=0.22,
                 color="red", length_includes_head=True, zorder=5)
        legend.append(Patch(color="red", label="robot"))
    handles = legend + [hnd for hnd in ax.get_legend_handles_labels()[0]]
    # a house shows 40 and more classes: the legend gets columns and the figure their width,
    # so the map keeps its size
    ncol = max(1, math.ceil(len(handles) / LEGEND_ROWS))
    fig.set_size_inches(7 + 1.9 * ncol, 7)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False, ncol=ncol)
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return str(path)
