"""Draw the node graph (the six nodes, their main topics, services and the action) as docs/graph.png.

Regenerate after a node gains or loses an interface:

    .venv/bin/python scripts/draw_graph.py [--out docs/graph.png]

The boxes and arrows are written out below, from the README's node table and the nodes'
sources (src/*/*/*_node.py). The script reads those sources as text, without importing rclpy,
and warns about any drawn name that one of the two nodes at the ends of an arrow never mentions.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

# name -> (centre x, centre y, package/executable, what it does, its sources: globs under the root)
NODES = {
    "sim_bridge": (2.0, 4.2, "prompter_sim_bridge/sim_bridge", "the pybullet robot and house",
                   ("src/prompter_sim_bridge/prompter_sim_bridge/sim_bridge_node.py",)),
    "vision": (6.5, 6.0, "prompter_perception/vision", "frames -> depth + instances\n(gt, noisy or learned)",
               ("src/prompter_perception/prompter_perception/vision_node.py",)),
    "semantic_map": (6.5, 3.3, "prompter_mapping/semantic_map", "the semantic map",
                     ("src/prompter_mapping/prompter_mapping/semantic_map_node.py",)),
    "controller": (11.2, 4.2, "prompter_controller/controller", "the Prompter policy",
                   ("src/prompter_controller/prompter_controller/controller_node.py",)),
    "language": (12.3, 7.5, "prompter_perception/language",
                 "instruction -> task plan\n(oracle: reads sim/evaluate_episode)",
                 ("src/prompter_perception/prompter_perception/language_node.py",)),
    "collocation": (11.2, 1.0, "prompter_llm/collocation", "p(target | landmark) from an LLM",
                    ("src/prompter_llm/prompter_llm/collocation_node.py",)),
    "runner": (2.2, 7.5, "prompter-benchmark, prompter-run-episode", "the episode runner: a client, not a node",
               ("src/*/*/run_episode.py", "src/*/*/benchmark.py")),   # found wherever they live
}
BOX_W, BOX_H = 3.3, 1.05
WIDTH = {"runner": 4.1, "language": 3.1}   # other boxes: BOX_W

TOPIC, SERVICE, ACTION = "topic", "service", "action"
STYLE = {TOPIC: dict(color="#1f5fa8", linestyle="-"),
         SERVICE: dict(color="#b5531c", linestyle=(0, (5, 3))),
         ACTION: dict(color="#2b8a3e", linestyle="-")}

# (from, to, kind, label, names to check in both sources, route, label position)
# A topic goes from publisher to subscriber; a service or action from client to server.  route:
# None for a straight line between the boxes, or (start, end, matplotlib connection style) with
# start and end as offsets from the box centres.
B = BOX_H / 2
EDGES = [
    ("sim_bridge", "vision", TOPIC, "camera/color/image_raw\ncamera/depth/image_raw\ncamera/instances/*",
     ["camera/color/image_raw", "camera/depth/image_raw", "camera/instances/image_raw"], None, (4.05, 5.55)),
    ("sim_bridge", "semantic_map", TOPIC, "camera/pose\ncamera/camera_info", ["camera/pose", "camera/camera_info"],
     None, (4.5, 4.3)),
    ("vision", "semantic_map", TOPIC, "perception/depth/image_raw\nperception/instances/*",
     ["perception/depth/image_raw", "perception/instances/image_raw", "perception/instances/labels"], None,
     (6.5, 4.65)),
    ("vision", "controller", TOPIC, "perception/*", ["perception/depth/image_raw"], None, (8.95, 5.3)),
    ("semantic_map", "controller", TOPIC, "semantic_map", ["\"semantic_map\""], None, (8.85, 3.75)),
    ("sim_bridge", "controller", TOPIC, "agent/pose, camera/pose, camera/camera_info",
     ["agent/pose", "camera/pose", "camera/camera_info"], ((0.5, -B), (-0.9, -B), "arc3,rad=0.3"), (6.45, 2.5)),
    ("controller", "sim_bridge", SERVICE, "sim/execute_action (+ sim/publish_observation)",
     ["sim/execute_action", "sim/publish_observation"], ((-0.4, -B), (-0.1, -B), "arc3,rad=-0.42"), (6.4, 1.8)),
    ("controller", "language", SERVICE, "language/parse", ["language/parse"], ((0.9, B), (-0.2, -B), "arc3,rad=0"),
     (11.95, 5.95)),
    ("controller", "collocation", SERVICE, "llm/collocation", ["llm/collocation"], None, (11.2, 2.1)),
    ("runner", "sim_bridge", SERVICE, "sim/reset_episode\nsim/evaluate_episode",
     ["sim/reset_episode", "sim/evaluate_episode"], ((-0.2, -B), (0.0, B), "arc3,rad=0"), (2.0, 5.95)),
    ("runner", "controller", ACTION, "follow_instruction (action)", ["follow_instruction"],
     ((2.05, 0.0), (-0.55, B), "angle,angleA=0,angleB=90,rad=0.4"), (7.3, 7.5)),
]
# what is not drawn, to keep the picture readable
NOTE = ("Also: the runner calls semantic_map/reset before each episode; with depth_sensor on, sim_bridge publishes "
        "camera/aligned_depth_to_color/image_raw for vision.\n"
        "Left out, for viewers only: controller/status, /goal, /path; semantic_map/obstacles, /explored, "
        "/layers/<class>; sim/status.")


def check_names() -> list:
    """Drawn names that a source at either end of an arrow does not mention."""
    missing = []
    for a, b, _kind, _label, names, _route, _pos in EDGES:
        for end in (a, b):
            text = "".join(f.read_text() for pattern in NODES[end][4] for f in sorted(ROOT.glob(pattern)))
            missing += [f"{end}: {n}" for n in names if n not in text]
    return missing


def _edge_point(node: str, towards) -> tuple:
    """Where the line from the box centre towards ``towards`` leaves the box."""
    x, y = NODES[node][:2]
    dx, dy = towards[0] - x, towards[1] - y
    if dx == 0 and dy == 0:
        return x, y
    w = WIDTH.get(node, BOX_W)
    s = min(w / 2 / abs(dx) if dx else float("inf"), BOX_H / 2 / abs(dy) if dy else float("inf"))
    return x + dx * s, y + dy * s


def draw(out: Path):
    fig = plt.figure(figsize=(14, 8.4), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, 14)
    ax.set_ylim(0, 8.4)
    ax.axis("off")
    for name, (x, y, exe, role, _src) in NODES.items():
        runner, w = name == "runner", WIDTH.get(name, BOX_W)
        ax.add_patch(FancyBboxPatch((x - w / 2, y - BOX_H / 2), w, BOX_H,
                                    boxstyle="round,pad=0.02,rounding_size=0.12",
                                    facecolor="#f4f4f4" if runner else "#e8f0fa",
                                    edgecolor="#777777" if runner else "#1f3b5c",
                                    linewidth=1.2 if runner else 1.8, linestyle="--" if runner else "-"))
        ax.text(x, y + 0.2, exe, ha="center", va="center", fontsize=10.5, fontweight="bold",
                family="monospace" if not runner else None)
        ax.text(x, y - 0.22, role, ha="center", va="center", fontsize=9, color="#333333", linespacing=1.1)
    for a, b, kind, label, _names, route, pos in EDGES:
        ca, cb = NODES[a][:2], NODES[b][:2]
        if route is None:
            pa, pb, connection = _edge_point(a, cb), _edge_point(b, ca), "arc3,rad=0"
        else:
            (oa, ob, connection) = route
            pa, pb = (ca[0] + oa[0], ca[1] + oa[1]), (cb[0] + ob[0], cb[1] + ob[1])
        style = STYLE[kind]
        ax.add_patch(FancyArrowPatch(pa, pb, arrowstyle="-|>", mutation_scale=18, shrinkA=2, shrinkB=2,
                                     connectionstyle=connection, color=style["color"],
                                     linestyle=style["linestyle"], linewidth=2.4 if kind == ACTION else 1.7))
        ax.text(*pos, label, ha="center", va="center", fontsize=9, color=style["color"], family="monospace",
                linespacing=1.15, bbox=dict(boxstyle="round,pad=0.18", facecolor="white", edgecolor="none", alpha=0.92))
    for kind, y, text in ((TOPIC, 1.17, "topic: publisher -> subscriber"),
                          (SERVICE, 0.92, "service: client -> server"),
                          (ACTION, 0.67, "action: client -> server")):
        ax.plot([0.25, 0.85], [y, y], color=STYLE[kind]["color"], linestyle=STYLE[kind]["linestyle"], linewidth=2)
        ax.text(0.95, y, text, va="center", fontsize=9)
    ax.text(0.25, 0.2, NOTE, fontsize=8.5, color="#555555", va="center", linespacing=1.3)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "graph.png"))
    args = ap.parse_args(argv)
    for m in check_names():
        print(f"draw_graph: warning: not found in the source of {m}", file=sys.stderr)
    draw(Path(args.out))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
