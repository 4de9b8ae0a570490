"""The switches are defined once (prompter_common/switches.py): the README's table is generated
from that definition, and every node holds its parameters to the same ranges."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from prompter_common.switches import IMPLIES, SWITCHES, table, value

REPO = Path(__file__).resolve().parents[2]
BEGIN, END = "<!-- switches:begin -->\n", "<!-- switches:end -->"


def test_the_readme_switch_table_is_the_generated_one():
    readme = (REPO / "README.md").read_text()
    assert BEGIN in readme and END in readme, "the README has lost its switch table markers"
    written = readme.split(BEGIN, 1)[1].split(END, 1)[0]
    assert written == table(), ("README.md's switch table differs from prompter_common/switches.py; "
                                "regenerate it with: python -m prompter_common.switches")


def test_every_switch_has_its_default_in_default_yaml_or_says_who_works_it_out():
    for s in SWITCHES.values():
        assert s.default is not None or s.default_text, f"{s.key}: no default in config/default.yaml"


def test_vision_learned_brings_its_overlay_unless_the_run_sets_those_switches_too():
    from prompter_common.launch import parse_sets
    sets = parse_sets(["vision=learned", "reach_margin=0.2"])
    assert sets["reach_margin"] == "0.2" and sets["floor_height"] == "0.25" and sets["instance_ids"] == "per_frame"
    assert IMPLIES[("vision", "learned")]["obstacle_max_depth"] == "2.0"


def test_every_implied_value_is_one_the_switch_allows():
    for implied in IMPLIES.values():
        for key, text in implied.items():
            SWITCHES[key].check(text)            # raises on a value the switch refuses


def test_a_switch_not_given_has_its_default_and_a_given_one_its_type():
    assert value({}, "search") == "llm" and value({}, "inflation_radius") is None
    assert value({"reach_margin": "0.5"}, "reach_margin") == 0.5
    with pytest.raises(ValueError, match="metres from 0 to 1"):
        value({"reach_margin": "2"}, "reach_margin")


def _run_node(exe: str, *params: str):
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ["ROS_DOMAIN_ID"])
    cmd = [str(Path(sys.prefix) / "bin" / exe), "--ros-args"] + [a for p in params for a in ("-p", p)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env)


@pytest.mark.graph
@pytest.mark.parametrize("exe, param, why", [
    ("semantic_map", "floor_height:=3.0", "floor_height"),                # past the switch's range
    ("controller", "reach_margin:=-0.5", "reach_margin"),                 # below it
    ("controller", "search:=greedy", "search"),                           # not one of its values
    ("controller", "inflation_radius:=wide", "inflation_radius"),         # not a number at all
])
def test_a_node_given_a_bad_parameter_exits_2_with_one_line(exe, param, why):
    proc = _run_node(exe, param)
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = [line for line in proc.stderr.splitlines() if line.strip() and "pybullet build time" not in line]
    assert len(lines) == 1 and "configuration error" in lines[0] and why in lines[0], proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
