"""Trace failed actions of in-process learned-vision episodes (diagnosis only)."""
import sys, json, collections
from prompter_common.launch import parse_sets
from prompter_common.switches import value
from prompter_common.profile import load_profile
from prompter_eval import inprocess as IP
from prompter_eval import episode_args as EA
from prompter_controller.switch_params import policy_params
from prompter_perception.vision.model import Perceiver
from prompter_sim_bridge.world.world import World
from prompter_sim_bridge.world.depth_sensor import DepthSensor
import argparse
ap = argparse.ArgumentParser(); EA.add_episode_args(ap); EA.add_set_arg(ap)
a = ap.parse_args(sys.argv[1:])
sets = parse_sets(a.set)
profile = load_profile(value(sets, "profile"))
source = EA.source(a); ids = EA.episode_ids(a, source)
params = policy_params(lambda k: value(sets, k))
perceiver = Perceiver(profile)
depth = sets.get("depth", "")
world = World(profile, depth_sensor=DepthSensor() if depth == "sensor" else None)
for eid in ids:
    log = []
    def trace(n, d, r):
        if r.code.name != "OK":
            log.append((n, d.action, d.planner, r.code.name, r.message, '|', d.message, '|', tuple(round(v, 2) for v in (world.x, world.y, world.yaw)), world.horizon))
    rec = IP.run(source.load(eid), profile, params, world=world, trace=trace, perceiver=perceiver,
                 map_params={k: float(sets[k]) for k in IP.MAP_SWITCHES if k in sets}, depth=depth)
    print(f"== {eid} success {rec['success']} steps {rec['steps']} fails {rec['failed_actions']} coll {rec['collisions']} {rec['reason']}", flush=True)
    for l in log:
        print("   ", *l, flush=True)
world.close()
