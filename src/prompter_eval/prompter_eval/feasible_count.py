"""``prompter-feasible``: which episodes of a set a robot's body cannot do at all
(``prompter_sim_bridge/feasible.py``), without running them: each episode is loaded, the check
made, and every infeasible one printed with the reason; the last line is
``PROFILE: K of N infeasible for this body``. A quick look at a new robot profile before a run.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter

from . import episode_args as EA


def main(argv=None) -> int:
    from prompter_common.profile import ProfileError, load_profile
    from prompter_sim_bridge import episodes
    from prompter_sim_bridge.feasible import infeasible
    from prompter_sim_bridge.world.world import World

    ap = argparse.ArgumentParser(prog="prompter-feasible", description=__doc__.splitlines()[0].split(": ", 1)[1])
    EA.add_episode_args(ap)
    ap.add_argument("--profile", action="append", default=[],
                    help="a robot_profiles name or YAML file (repeat for several; default alfred_agent)")
    a = ap.parse_args(argv)
    try:
        profiles = [load_profile(p) for p in (a.profile or ["alfred_agent"])]
        src = EA.source(a)
        ids = EA.episode_ids(a, src)
    except OSError as e:
        print(f"prompter-feasible: --ids: {e}", file=sys.stderr)
        return 2
    except (ProfileError, episodes.EpisodeError) as e:
        print(f"prompter-feasible: {e}", file=sys.stderr)
        return 2
    for profile in profiles:
        world, why = World(profile), Counter()
        try:
            for eid in ids:
                world.reset(src.load(eid))
                reason = infeasible(world)
                if reason:
                    why[reason.split(" (")[0]] += 1
                    print(f"{profile.name} {eid}: {reason}", flush=True)
        finally:
            world.close()
        for reason, n in why.most_common():
            print(f"{profile.name}: {n} x {reason}")
        print(f"{profile.name}: {sum(why.values())} of {len(ids)} infeasible for this body", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
