"""``prompter-sim-bench``: steps per second of the world core against rendering alone.

A step is an action plus the render of RGB, depth and instances; render-only is pybullet
drawing the same scene from the same pose with no action.  The ratio is what the world's own
bookkeeping costs on top of the renderer (the physical limit of any loop that renders).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time

from prompter_common.profile import ProfileError, load_profile

from . import episodes
from .world.world import World

# rotations and tilts always succeed (so every step renders); MoveAhead may be blocked
PATTERN = ("RotateLeft", "MoveAhead", "LookDown", "RotateRight", "MoveAhead", "LookUp", "RotateLeft", "RotateLeft")


def measure(world: World, steps: int) -> tuple:
    """Steps and renders interleaved one by one, so both see the same machine load."""
    stepped = render_only = 0.0
    rendered = 0
    for k in range(steps):
        t0 = time.perf_counter()
        rendered += world.step(PATTERN[k % len(PATTERN)]).success
        t1 = time.perf_counter()
        world.render()
        t2 = time.perf_counter()
        stepped, render_only = stepped + (t1 - t0), render_only + (t2 - t1)
    return steps / stepped, steps / render_only, rendered


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="prompter-sim-bench", description=__doc__)
    parser.add_argument("--scenes", choices=episodes.SOURCES, default="procedural")
    parser.add_argument("--episode", default=None,
                        help="episode whose scene is measured (default: procedural/Kitchen/0, or with "
                             "--scenes alfred the first episode of valid_seen)")
    parser.add_argument("--alfred-root", default=None)
    parser.add_argument("--steps", type=int, default=200, help="steps per run")
    parser.add_argument("--runs", type=int, default=5, help="runs; the medians are printed")
    parser.add_argument("--profile", default="alfred_agent")
    args = parser.parse_args(argv)
    try:
        profile = load_profile(args.profile)
        source = episodes.make_source(args.scenes, args.alfred_root)
        if args.episode is None:
            args.episode = "procedural/Kitchen/0" if args.scenes == "procedural" else \
                episodes.episode_ids(source, "valid_seen", 1)[0]
        scene = source.load(args.episode)
    except (ProfileError, episodes.EpisodeError) as e:
        print(f"prompter-sim-bench: {e}", file=sys.stderr)
        return 2
    world = World(profile, max_steps=10 ** 9, max_failures=10 ** 9)
    rates = []
    for run in range(args.runs):
        world.reset(scene)
        a, b, rendered = measure(world, args.steps)
        rates.append((a, b))
        print(f"run {run + 1}: steps/s {a:.1f}  render-only/s {b:.1f}  ({rendered}/{args.steps} steps rendered)")
    a = statistics.median(r[0] for r in rates)
    b = statistics.median(r[1] for r in rates)
    ratio = statistics.median(r[0] / r[1] for r in rates)
    cam = profile.camera
    print(f"{args.episode} at {cam.width}x{cam.height_px}, median of {args.runs} runs of {args.steps} steps")
    print(f"steps/s: {a:.1f}  render-only/s: {b:.1f}  ratio: {ratio:.2f}")
    world.close()
    return 0
