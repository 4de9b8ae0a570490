"""``prompter-map-bench``: median time of one semantic-map update per camera frame.

Frames are rendered once by the real simulator walking through a procedural house, then fed
to fresh maps of each size (fixed size, no growth, so the size is what is compared).  Equal
medians on the 12 m and the 20 m map are the point: a frame's cost follows what the camera
sees, not how big the map is.
"""
from __future__ import annotations

import argparse
import statistics
import time

from prompter_common.camera import quaternion_to_rotation
from prompter_common.profile import load_profile

from prompter_mapping.semantic_map import SemanticMap

# turns always render; moves may be blocked (then the frame repeats the last view, still a frame)
WALK = ("RotateLeft", "MoveAhead", "MoveAhead", "LookDown", "RotateRight", "MoveAhead", "LookUp", "RotateLeft",
        "MoveAhead", "RotateLeft", "MoveAhead", "RotateRight")


def render_frames(episode: str, profile, count: int):
    from prompter_sim_bridge.episodes import ProceduralSource
    from prompter_sim_bridge.world import World

    world = World(profile, max_steps=10 ** 9, max_failures=10 ** 9)
    frames = [world.reset(ProceduralSource().load(episode))]
    k = 0
    while len(frames) < count:
        obs = world.step(WALK[k % len(WALK)]).observation
        k += 1
        if obs is not None:
            frames.append(obs)
    intrinsics = world.intrinsics
    world.close()
    return frames, intrinsics


def time_updates(frames, intrinsics, size_m: float, profile, runs: int):
    times = []
    for _ in range(runs):
        smap = SemanticMap(size_m=size_m, grow=False, camera_height=profile.camera.height)
        for obs in frames:
            position, q = obs.camera_pose
            rotation = quaternion_to_rotation(q)
            t0 = time.perf_counter()
            smap.update(obs.depth, obs.instances, obs.labels, position, rotation, intrinsics)
            times.append(time.perf_counter() - t0)
    return times


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="prompter-map-bench", description=__doc__)
    parser.add_argument("--episode", default="procedural/House/0", help="procedural scene the frames come from")
    parser.add_argument("--frames", type=int, default=40, help="frames rendered")
    parser.add_argument("--runs", type=int, default=5, help="passes over the frames per map size")
    parser.add_argument("--sizes", type=float, nargs="+", default=[12.0, 20.0], help="map sides, m")
    parser.add_argument("--profile", default="alfred_agent")
    args = parser.parse_args(argv)
    profile = load_profile(args.profile)
    frames, intrinsics = render_frames(args.episode, profile, args.frames)
    medians = {}
    for size in args.sizes:
        times = time_updates(frames, intrinsics, size, profile, args.runs)
        medians[size] = statistics.median(times) * 1000
        print(f"{size:g} m map ({int(round(size / 0.05))} cells a side): median {medians[size]:.2f} ms, "
              f"p90 {sorted(times)[int(0.9 * len(times))] * 1000:.2f} ms over {len(times)} updates")
    cam = profile.camera
    line = "  ".join(f"{s:g} m {m:.2f} ms" for s, m in medians.items())
    print(f"map update ({cam.width}x{cam.height_px} frames of {args.episode}): {line}  "
          f"(median of {len(frames) * args.runs} frames)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
