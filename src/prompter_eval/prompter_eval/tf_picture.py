"""``prompter-tf-picture``: a recorded episode's tf drawn top-down, as a tf viewer shows it.

Reads one MCAP file of ``prompter-benchmark --record`` and uses only its /tf, /tf_static and a
CameraInfo (nothing from the simulator): it composes fixed frame -> odom -> base_link ->
camera_link -> optical frame itself and draws, in the fixed frame, the base_link path, the
robot's axes (x red, y green) every few poses, the camera's view on the floor at a few poses,
the map and odom origins, and beside it the camera's height and tilt over the episode.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from prompter_common import frames
from prompter_common.camera import quaternion_to_rotation

# ---- ROS-free: a tf buffer for one file, and the camera's view on the floor ----------------


def matrix(xyz, q) -> np.ndarray:
    """4x4 parent <- child of a transform's translation and quaternion (x, y, z, w)."""
    m = np.eye(4)
    m[:3, :3] = quaternion_to_rotation(q)
    m[:3, 3] = xyz
    return m


class TfBuffer:
    """tf2's buffer cut down to one recording: the latest /tf_static per child, and every /tf
    transform per child under its stamp.  A lookup takes each link at its latest stamp at or
    before the one asked, as tf2 does; the graph stamps a whole chain at once, so they agree."""

    def __init__(self):
        self.static: Dict[str, Tuple[str, np.ndarray]] = {}
        self.dynamic: Dict[str, List[Tuple[int, str, np.ndarray]]] = {}

    def add(self, parent: str, child: str, stamp_ns: int, xyz, q, static: bool = False) -> None:
        if static:
            self.static[child] = (parent, matrix(xyz, q))
        else:
            self.dynamic.setdefault(child, []).append((stamp_ns, parent, matrix(xyz, q)))

    def stamps(self, child: str) -> List[int]:
        return sorted({s for s, _, _ in self.dynamic.get(child, [])})

    def parent(self, child: str) -> Optional[str]:
        if child in self.static:
            return self.static[child][0]
        return max(self.dynamic[child], key=lambda e: e[0])[1] if child in self.dynamic else None

    def chain(self, frame: str) -> List[str]:
        """The frames from the tree's root down to ``frame``."""
        out = [frame]
        while self.parent(out[-1]) is not None and len(out) < 64:   # 64: a loop, not a tree
            out.append(self.parent(out[-1]))
        return out[::-1]

    def link(self, child: str, stamp_ns: int) -> np.ndarray:
        if child in self.static:
            return self.static[child][1]
        before = [e for e in self.dynamic.get(child, []) if e[0] <= stamp_ns]
        if not before:
            raise LookupError(f"no transform to {child!r} at or before stamp {stamp_ns}")
        return max(before, key=lambda e: e[0])[2]

    def lookup(self, root: str, frame: str, stamp_ns: int) -> np.ndarray:
        """4x4 root <- frame at ``stamp_ns``."""
        chain = self.chain(frame)
        if root not in chain:
            raise LookupError(f"{frame!r} is not below {root!r} (its chain: {' -> '.join(chain)})")
        m = np.eye(4)
        for child in chain[chain.index(root) + 1:]:
            m = m @ self.link(child, stamp_ns)
        return m


def corner_rays(k: Sequence[float], width: int, height: int) -> np.ndarray:
    """The image's four corner rays in the optical frame (z forward, x right, y down), through
    the pixels' outer edges: top-left, top-right, bottom-right, bottom-left."""
    fx, cx, fy, cy = k[0], k[2], k[4], k[5]
    return np.array([[(u - cx) / fx, (v - cy) / fy, 1.0]
                     for u, v in [(-0.5, -0.5), (width - 0.5, -0.5), (width - 0.5, height - 0.5),
                                  (-0.5, height - 0.5)]])


def floor_footprint(camera: np.ndarray, rays: np.ndarray, reach: float) -> np.ndarray:
    """(4, 2) fixed-frame xy of where the corner rays of a camera (4x4 fixed <- optical) meet
    the floor (z = 0), each cut at ``reach`` metres along the floor: a ray at or above the
    horizon never meets it, so it stands for the far edge of what the camera sees."""
    origin, out = camera[:3, 3], []
    for d in rays @ camera[:3, :3].T:
        flat = math.hypot(d[0], d[1])
        t = -origin[2] / d[2] if d[2] < 0 else math.inf
        t = min(t, reach / flat) if flat > 0 else t
        out.append(origin[:2] + t * d[:2])
    return np.array(out)


def height_and_tilt(camera: np.ndarray) -> Tuple[float, float]:
    """Metres above the floor, and degrees the optical axis (z) points below the horizon."""
    z = camera[:3, 2]
    return float(camera[2, 3]), math.degrees(math.atan2(-z[2], math.hypot(z[0], z[1])))


# ---- the recording ----------------------------------------------------------------------------


class RecordingError(ValueError):
    """A file this tool cannot draw, with the one line saying why."""


def read(path: Path):
    """(TfBuffer, the CameraInfo of the images or None) of one MCAP recording."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from .recorder import message_class
    buf, infos, topics, tf_count = TfBuffer(), {}, set(), 0
    try:
        with open(path, "rb") as f:
            for schema, channel, message in make_reader(f).iter_messages():
                topics.add(channel.topic)
                if channel.topic in ("/tf", "/tf_static"):
                    msg = deserialize_message(message.data, message_class(schema.name))
                    for t in msg.transforms:
                        tr, r = t.transform.translation, t.transform.rotation
                        buf.add(t.header.frame_id, t.child_frame_id,
                                t.header.stamp.sec * 10**9 + t.header.stamp.nanosec,
                                (tr.x, tr.y, tr.z), (r.x, r.y, r.z, r.w), channel.topic == "/tf_static")
                    tf_count += channel.topic == "/tf"
                elif schema is not None and schema.name.endswith("CameraInfo") and channel.topic not in infos:
                    infos[channel.topic] = deserialize_message(message.data, message_class(schema.name))
    except OSError as e:
        raise RecordingError(f"cannot read {path}: {e.strerror or e}")
    except Exception as e:     # not an MCAP file, or one cut short
        raise RecordingError(f"{path} is not a readable MCAP recording ({type(e).__name__}: {e})")
    if not tf_count:
        raise RecordingError(f"{path} has no /tf messages (its topics: {', '.join(sorted(topics)) or 'none'}); "
                             f"record with /tf among --record-topics")
    # the colour image's own, else any image's
    info = infos.get("/camera/color/camera_info") or next(iter(infos.values()), None)
    return buf, info


# ---- the picture ------------------------------------------------------------------------------


def poses(buf: TfBuffer, optical: str):
    """Per base_link stamp: (seconds since the first, fixed <- base_link, fixed <- optical),
    the fixed frame, and fixed <- odom at the first stamp."""
    chain = buf.chain(optical)
    for needed in (frames.ODOM, frames.BASE):
        if needed not in chain:
            raise RecordingError(f"the recorded tf has no {needed!r} above {optical!r} "
                                 f"(its chain: {' -> '.join(chain)})")
    root, stamps = chain[0], buf.stamps(frames.BASE)
    out = [((s - stamps[0]) / 1e9, buf.lookup(root, frames.BASE, s), buf.lookup(root, optical, s)) for s in stamps]
    return out, root, buf.lookup(root, frames.ODOM, stamps[0])


def _axes(ax, m: np.ndarray, length: float, width: float, label: str = "", **kw):
    """A frame's x (red) and y (green) axes, top-down."""
    o = m[:2, 3]
    for col, colour in ((0, "#d62728"), (1, "#2ca02c")):
        ax.quiver(*o, *(m[:2, col] * length), color=colour, angles="xy", scale_units="xy", scale=1,
                  width=width, zorder=4, **kw)
    if label:
        ax.annotate(label, o, xytext=(-4, -4), textcoords="offset points", ha="right", va="top", fontsize=9)


def draw(path: Path, out: Path, reach: float = 2.5, hfov_deg: float = 60.0, n_axes: int = 24,
         n_views: int = 5) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    buf, info = read(path)
    leaves = [c for c, (p, _) in buf.static.items() if c not in {p2 for p2, _ in buf.static.values()}]
    optical = info.header.frame_id if info is not None else (leaves[0] if leaves else frames.CAMERA)
    seq, root, odom = poses(buf, optical)
    if info is not None:
        rays, fov = corner_rays(info.k, info.width, info.height), f"K of {info.width}x{info.height} camera_info"
    else:      # no camera_info recorded: a square image of the given field of view
        f = 0.5 / math.tan(math.radians(hfov_deg) / 2)
        rays, fov = corner_rays([f, 0, 0.5, 0, f, 0.5], 1, 1), f"hfov {hfov_deg:g} deg (no camera_info)"
    t = np.array([s[0] for s in seq])
    xy = np.array([s[1][:2, 3] for s in seq])
    views = np.unique(np.linspace(0, len(seq) - 1, min(n_views, len(seq))).round().astype(int))
    colours = plt.get_cmap("plasma")(np.linspace(0.0, 0.8, len(views)))

    fig = plt.figure(figsize=(11.5, 6.6))
    grid = fig.add_gridspec(2, 2, width_ratios=[2.4, 1], hspace=0.35, wspace=0.22)
    ax = fig.add_subplot(grid[:, 0])
    for i, colour in zip(views, colours):
        cam, foot = seq[i][2], floor_footprint(seq[i][2], rays, reach)
        ax.fill(*foot.T, color=colour, alpha=0.18, lw=0, zorder=1)
        ax.plot(*np.vstack([foot, foot[:1]]).T, color=colour, lw=1.2, zorder=2)
        for corner in foot:               # the frustum's edges from the lens, seen from above
            ax.plot(*np.array([cam[:2, 3], corner]).T, color=colour, lw=0.7, ls=":", zorder=2)
        ax.annotate(f"t={t[i]:.1f}s", foot.mean(axis=0), color=colour, fontsize=8, ha="center", zorder=5)
    line, = ax.plot(*xy.T, color="0.25", lw=1.5, zorder=3, label=f"{frames.BASE} path ({len(seq)} stamps)")
    ax.plot(*xy[0], "o", color="0.25", ms=6, zorder=5)
    ax.plot(*xy[-1], "s", color="0.25", ms=6, zorder=5)
    ax.annotate("start", xy[0], xytext=(6, 6), textcoords="offset points", fontsize=8)
    ax.annotate("end", xy[-1], xytext=(6, -10), textcoords="offset points", fontsize=8)
    for i in np.unique(np.linspace(0, len(seq) - 1, min(n_axes, len(seq))).round().astype(int)):
        _axes(ax, seq[i][1], 0.22, 0.0035)
    _axes(ax, np.eye(4), 0.5, 0.006, root)
    _axes(ax, odom, 0.4, 0.006, frames.ODOM)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.set_xlabel(f"{root} x (m)")
    ax.set_ylabel(f"{root} y (m)")
    ax.set_title(f"top-down in {root}: {frames.BASE} axes (x red, y green), camera views", fontsize=9)
    from matplotlib.patches import Patch
    view = Patch(color=colours[0], alpha=0.3, label=f"camera view on the floor (to {reach:g} m)")
    ax.legend(handles=[line, view], loc="best", fontsize=8)

    height, tilt = np.array([height_and_tilt(s[2]) for s in seq]).T
    for row, (values, label) in enumerate([(height, "camera height\nabove the floor (m)"),
                                           (tilt, "camera tilt: optical z\nbelow the horizon (deg)")]):
        side = fig.add_subplot(grid[row, 1])
        side.step(t, values, where="post", color="0.25", lw=1.2)
        for i, colour in zip(views, colours):
            side.plot(t[i], values[i], "o", color=colour, ms=5)
        side.set_ylabel(label, fontsize=9)
        if row == 0:
            side.set_title(f"{optical} in {root}", fontsize=9)
        side.set_xlabel("time since first stamp (s)", fontsize=8)
        side.grid(True, lw=0.4, alpha=0.5)
        span = values.max() - values.min()
        side.set_ylim(values.min() - max(0.1 * span, 0.05 if row == 0 else 5),
                      values.max() + max(0.1 * span, 0.05 if row == 0 else 5))
    fig.suptitle(f"{path.name}: drawn from its /tf, /tf_static and camera_info alone ({fov})", fontsize=10)
    fig.savefig(out, dpi=85, bbox_inches="tight")
    plt.close(fig)
    return f"{out}: {len(seq)} stamps over {t[-1]:.1f} s, {frames.BASE} travelled " \
           f"{np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)):.2f} m"


def main(argv: List[str] = None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-tf-picture", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording", type=Path, help="an MCAP file (OUT/recordings/<episode>.mcap of --record)")
    ap.add_argument("--out", type=Path, default=Path("tf_picture.png"), help="the PNG to write")
    ap.add_argument("--reach", type=float, default=2.5, help="how far along the floor a view is drawn (m)")
    ap.add_argument("--hfov", type=float, default=60.0, help="field of view (deg) where no camera_info is recorded")
    ap.add_argument("--axes", type=int, default=24, help="how many base_link axes along the path")
    ap.add_argument("--views", type=int, default=5, help="at how many poses the camera's view is drawn")
    a = ap.parse_args(argv)
    try:
        print(draw(a.recording, a.out, a.reach, a.hfov, a.axes, a.views))
    except (RecordingError, LookupError) as e:
        print(f"prompter-tf-picture: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
