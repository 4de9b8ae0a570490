"""The run-level switches, each defined once: the node and parameter it sets, its type, allowed
values or range, and its help, here; its default in config/default.yaml; what a switch brings
with it in an overlay file beside that (config/learned_vision.yaml, Nav2 style). See
docs/design.md §11.

Everything that knows a switch reads it from here: ``--set key=value`` on every command that runs
episodes (``launch.parse_sets``), each node's parameter declaration (``node_support.switch``,
with the range as a ROS descriptor), the in-process runner, and the README's switch table
(:func:`table`, which a test holds against the README). ROS-free.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Dict, Optional, Tuple, Union

import yaml

Value = Union[str, float, None]


@dataclass(frozen=True)
class Switch:
    key: str
    node: str                       # the node that reads it; "*": every node; "runner": the episode runner
    param: str                      # that node's parameter
    help: str                       # the README's meaning column (markdown)
    choices: Tuple[str, ...] = ()   # allowed values of a text switch
    low: Optional[float] = None     # range of a numeric switch
    high: Optional[float] = None
    values_text: str = ""           # how the README names a numeric switch's values
    default_text: str = ""          # the README's default, where the value alone would not say it
    unset: Optional[float] = None   # a numeric parameter's "not set" value (the node then works it out)
    default: Value = None           # from config/default.yaml; None: the node works it out (``default_text``)

    @property
    def numeric(self) -> bool:
        return self.low is not None

    def check(self, value: str) -> Value:
        """``value`` as given on a command line -> the parameter's value; ValueError says what is allowed."""
        if self.choices:
            if value not in self.choices:
                raise ValueError(f"expected one of {', '.join(self.choices)}")
            return value
        if not self.numeric:
            return value
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not self.low <= number <= self.high:
            raise ValueError(f"expected {self.values_text}")
        return number

    def description(self) -> str:
        """The help as a ROS parameter description: plain text, with what is allowed."""
        text = re.sub(r"\[([^\]]+)\]\([^)]*\)", r"\1", self.help).replace("`", "")
        if self.choices:
            return f"{text} One of: {', '.join(self.choices)}."
        if self.numeric:
            unset = f"; {self.unset:g} = {self.default_text}" if self.unset is not None else ""
            return f"{text} ({self.values_text}{unset})."
        return f"{text} ({self.values_text})." if self.values_text else text


_ALL = (
    Switch("vision", "vision", "mode",
           "perception source (`gt` = the paper's \"+ gt vision\"; `noisy` = gt degraded by the seeded error "
           "model of `prompter_perception/noisy.py`; `learned` = the network reading the RGB frame alone, "
           "see [Vision](docs/results/vision.md))", choices=("gt", "noisy", "learned")),
    Switch("noise_strength", "vision", "noise_strength",
           "with `vision=noisy`: how strong the errors are", low=0.0, high=1.0, values_text="a number from 0 to 1"),
    Switch("depth", "vision", "depth",
           "where depth comes from: the network's estimate from RGB (the paper's RGB-only setting), the "
           "robot's depth camera (RGB-D: the simulator's model of an Intel RealSense D435, see "
           "[Depth camera](docs/results/depth.md); with `vision=learned` the network fills its holes), or "
           "the simulator's truth", choices=("learned", "sensor", "gt"),
           default_text="the vision mode's own, `learned` or `gt`"),
    Switch("depth_sensor", "sim_bridge", "depth_sensor",
           "the simulator renders the depth camera and publishes it on "
           "`camera/aligned_depth_to_color/image_raw`", choices=("off", "on")),
    Switch("language", "language", "mode",
           "instruction parser: the fine-tuned MiniLM reading the text, or the episode's ground-truth parse "
           "(`oracle` = the paper's \"+ gt lang.\"; see [Instructions](docs/results/parser.md))",
           choices=("learned", "oracle")),
    Switch("search", "controller", "search",
           "where p(target given landmark) comes from: the language model; equal for every landmark; a fixed "
           "random weight per (target, landmark); equal on the landmarks ALFRED's rules allow for the target; "
           "placement counts of training scenes; or where this episode's scene put it (ground truth, the "
           "upper bound; see [Search](docs/results/search.md))",
           choices=("llm", "uniform", "random", "allowed", "statistics", "oracle")),
    Switch("inflation_radius", "controller", "inflation_radius",
           "obstacle inflation; the paper's \"incorrect enlargement\" is 0.10", low=0.0, high=10.0,
           values_text="metres from 0 to 10", default_text="the profile's radius", unset=-1.0),
    Switch("reach", "controller", "reach",
           "reach from the target's 3D points, or from raw depth", choices=("corrected", "raw")),
    Switch("interaction_offset", "controller", "interaction_offset",
           "stand back for deforming actions (opening doors)", choices=("on", "off")),
    Switch("reach_margin", "controller", "reach_margin",
           "act only when the target looks this much nearer than the arm's reach: a margin for depth errors",
           low=0.0, high=1.0, values_text="metres from 0 to 1"),
    Switch("instance_ids", "controller", "instance_ids",
           "whether perception keeps one id per object; with `per_frame` the policy knows the instances it "
           "opened, set aside or found full by where they lie", choices=("stable", "per_frame")),
    Switch("triangulate", "controller", "triangulate",
           "place the target where its rays from the frames of a subtask cross (motion stereo), not at one "
           "frame's depth; once placed so, the reach margin is 0.1 m (the controller's `triangulated_margin`)",
           choices=("on", "off")),
    Switch("pieces_by_place", "controller", "pieces_by_place",
           "after slicing, any pickupable whose ray passes within 0.15 m of where the robot cut is the piece "
           "to pick up (the network never saw a sliced piece)", choices=("on", "off")),
    Switch("put_alias", "controller", "put_alias",
           "an object put down to be picked up again (heated, cooled, rinsed) is also known by the class the "
           "network gave the largest pickupable that appeared on the put's line of sight in the next view "
           "(a heated apple slice looks like a candle)", choices=("on", "off")),
    Switch("see_through", "controller", "see_through",
           "once a target's rays place it, the map's obstacles on the line of sight to it, up to 0.6 m short "
           "of it, are taken for depth errors: a corridor twice the robot's radius wide each side is cleared; "
           "the robot's collisions still mark whatever was there", choices=("on", "off")),
    Switch("floor_height", "semantic_map", "floor_height",
           "the semantic map counts points lower than this as floor, not obstacle: learned depth reads the "
           "floor a few per cent too near, which lifts it out of a 5 cm band",
           low=0.0, high=1.0, values_text="metres from 0 to 1"),
    Switch("floor_clearing", "semantic_map", "floor_clearing",
           "a map cell stays an obstacle only while its obstacle points outnumber this many times the floor "
           "points seen in it: the floor seen there again clears what a depth error put there",
           low=0.0, high=100.0, values_text="a ratio from 0 to 100 (0: off)"),
    Switch("obstacle_max_depth", "semantic_map", "obstacle_max_depth",
           "obstacles only from points read nearer than this: learned depth errs more the farther it looks, "
           "and the robot comes near whatever it could hit", low=0.1, high=20.0,
           values_text="metres from 0.1 to 20", default_text="the map's whole `max_depth`, 5 m", unset=-1.0),
    Switch("explore_unseen", "controller", "explore_unseen",
           "the search's chance of heading for the nearest unsearched frontier is the collocation mass of the "
           "landmarks not on the map yet (`off`: the paper's rule, mapped landmarks only)", choices=("on", "off")),
    Switch("try_where_blocked", "controller", "try_where_blocked",
           "when a move towards a target in view is blocked (most often by the furniture the target is on), "
           "act from where the robot stands if the target is within the arm's whole reach, without "
           "`reach_margin` (chosen on `train`)", choices=("on", "off")),
    Switch("same_word", "controller", "same_word",
           "with the target found nowhere, the rest of the plan asks for a class English calls by the same "
           "word instead, each once (a butter knife for \"the knife\", a side table for \"the table\", a desk "
           "lamp for \"the lamp\"; `vocabulary.same_word`)", choices=("on", "off")),
    Switch("min_confidence", "controller", "min_confidence",
           "an instruction whose parse is less sure than this is refused at once (\"instruction not "
           "understood\") instead of carried out as a guess; `prompter-language-refusal` measures it",
           low=0.0, high=1.0, values_text="a confidence from 0 to 1 (0: refuse nothing)"),
    Switch("profile", "*", "profile", "which robot",
           values_text="a `robot_profiles` name or a path to a YAML file"),
    Switch("instructions", "runner", "instructions",
           "the high-level instruction alone, or with the step-by-step ones", choices=("goal", "goal+steps"),
           default="goal"),     # the runner's, not a node parameter: its default lives here
)


def config_dir() -> Path:
    """config/ of the source tree, or its installed copy (share/prompter_common/config, found
    through the ament index in a colcon install)."""
    env = os.environ.get("PROMPTER_CONFIG_DIR")
    if env:
        return Path(env)
    for parent in Path(__file__).resolve().parents:
        if (parent / "config" / "default.yaml").is_file():
            return parent / "config"
    from .share import installed
    return installed("config")


def _parameters(name: str) -> Dict[Tuple[str, str], object]:
    """(node, parameter) -> value of a ROS parameter file in config/ (node "*" for ``/**``)."""
    data = yaml.safe_load((config_dir() / name).read_text()) or {}
    return {("*" if node == "/**" else node.lstrip("/"), param): v
            for node, section in data.items() for param, v in (section or {}).get("ros__parameters", {}).items()}


def _switch_values(name: str, switches) -> Dict[str, Value]:
    """A config file's values of the switches, checked: a bad value there is an error at start."""
    by_param = {(s.node, s.param): s for s in switches}
    out = {}
    for where, v in _parameters(name).items():
        s = by_param.get(where)
        if s is not None:
            if s.unset is not None and v == s.unset:
                continue
            try:
                s.check(str(v))
            except ValueError as e:
                raise ValueError(f"config/{name}: {where[0]} {where[1]}: {v!r}: {e}") from None
            out[s.key] = str(v)
    return out


_DEFAULTS = _switch_values("default.yaml", _ALL)
SWITCHES: Dict[str, Switch] = {s.key: replace(s, default=s.check(_DEFAULTS[s.key])) if s.key in _DEFAULTS else s
                               for s in _ALL}
# A switch's value and the overlay it brings: the overlay's switches take its values unless the
# run sets them too (launch.parse_sets).
OVERLAYS = {("vision", "learned"): "learned_vision.yaml", ("depth", "sensor"): "depth_sensor.yaml"}
IMPLIES = {given: _switch_values(name, _ALL) for given, name in OVERLAYS.items()}


def value(sets: Dict[str, str], key: str) -> Value:
    """A switch's value in a run: what ``sets`` (``launch.parse_sets``) gives it, else its default."""
    switch = SWITCHES[key]
    return switch.check(sets[key]) if key in sets else switch.default


def _code(value) -> str:
    return f"`{value:g}`" if isinstance(value, float) else f"`{value}`"


def table() -> str:
    """The README's switch table, in markdown."""
    rows = ["| key | values | default | meaning |", "| --- | --- | --- | --- |"]
    for s in SWITCHES.values():
        values = ", ".join(f"`{c}`" for c in s.choices) if s.choices else s.values_text or "text"
        default = s.default_text or _code(s.default)
        implied = [f"`{k}={v}` sets {_code(float(got[s.key]) if s.numeric else got[s.key])}"
                   for (k, v), got in IMPLIES.items() if s.key in got]
        default = "; ".join([default] + implied)
        rows.append(f"| `{s.key}` | {values} | {default} | {s.help} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":      # python -m prompter_common.switches: the table to paste into the README
    print(table(), end="")
