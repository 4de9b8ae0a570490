"""prompter-graph-profile: one episode on a graph whose nodes time themselves; every node writes
its profile as it stops, and the table accounts for each node's CPU per agent step."""
from __future__ import annotations

import json

from prompter_eval import graph_profile

EPISODE = "procedural/room/pick_and_place_simple/0"


def test_one_episode_profiles_every_node(tmp_path, capsys):
    out = tmp_path / "profile"
    assert graph_profile.main(["--scenes", "procedural", "--ids", str(_ids(tmp_path)), "--set", "language=oracle",
                               "--out", str(out)]) == 0
    nodes = {p.stem: json.loads(p.read_text()) for p in (out / "nodes").glob("*.json")}
    assert set(nodes) == {"sim_bridge", "language", "vision", "semantic_map", "collocation", "controller"}
    sim, ctl = nodes["sim_bridge"]["rows"], nodes["controller"]["rows"]
    steps = sim["srv sim/execute_action"]["n"]
    assert steps > 5 and ctl["call sim/execute_action"]["n"] == steps
    assert ctl["policy decide"]["n"] >= steps and sim["world step + render"]["cpu_s"] > 0
    image = nodes["semantic_map"]["rows"]["sub /perception/depth/image_raw"]
    assert image["n"] >= steps and len(image["transit_ms"]) == image["n"]
    assert sim["pub /camera/depth/image_raw"]["bytes"] / sim["pub /camera/depth/image_raw"]["sized"] > 300 * 300 * 4
    table = (out / "profile.md").read_text()
    assert f"{steps} agent steps" in table and "| sim_bridge | `world step + render` |" in table
    assert table in capsys.readouterr().out


def _ids(tmp_path):
    path = tmp_path / "ids.txt"
    path.write_text(EPISODE + "\n")
    return path
