"""What ``prompter-fuzz`` sends, as plain data (no rclpy): instructions drawn with hypothesis,
malformed frames for the vision and map inputs, malformed requests for every service type of
the graph, each with what its answer or the reading node's log must say.

The hand-written texts hold no NUL: a ROS string ends at one on the wire (the reader gets "Ap"
of "Ap\0ple"), so it tests nothing the text before it does not; the drawn instructions keep them.

Message fields are dicts (nested for nested messages, bytes for ``uint8[]``); ``fuzz.py``
turns them into messages. An expectation maps an answer's attribute path (``results.*.reason``:
every element) to a value: text must be contained in it, ``""`` only asks that it is not empty;
other values must be equal.
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from prompter_common import vocabulary as V
from prompter_common.camera import optical_rotation, rotation_to_quaternion

BYTES = {"rgb8": 3, "mono8": 1, "32FC1": 4, "32SC1": 4}     # bytes per pixel
WRONG = {"rgb8": "mono8", "mono8": "rgb8", "32FC1": "32SC1", "32SC1": "32FC1"}  # supported, but not this one's


# -- instructions --------------------------------------------------------------------------------
_GLUE = ("put", "place", "pick", "up", "the", "a", "an", "in", "on", "into", "from", "cold", "hot", "clean",
         "slice", "sliced", "chilled", "heated", "rinse", "look", "at", "under", "light", "lamp", "and", "then",
         "two", "both", "table", "counter", "fridge", "microwave", "sink", "knife", "with", "of", "to", "go")


def _words() -> Tuple[str, ...]:
    return tuple(sorted(set(_GLUE) | {c.lower() for c in V.OBJECTS} | set(V.OBJECTS)))


def instruction_strategy():
    """Any unicode text (hypothesis leaves out surrogates, which UTF-8 cannot carry), text of
    control, format, space and combining characters only (often empty), English-like word
    salads, clean or with garbage inside, and very long strings."""
    from hypothesis import strategies as st
    salad = st.lists(st.sampled_from(_words()), min_size=1, max_size=30).map(" ".join)
    return st.one_of(
        st.text(),
        st.text(st.characters(categories=("Cc", "Cf", "Zs", "Zl", "Zp", "Mn"))),
        salad,
        st.tuples(salad, st.text(max_size=30), salad).map(" ".join),
        st.one_of(st.tuples(salad, st.integers(100, 1000)).map(lambda t: " ".join([t[0]] * t[1])),  # to ~200k chars
                  st.integers(4000, 100_000).map(lambda n: "a" * n)),                              # one huge word
    )


def instructions(n: int, seed: int = 0) -> List[str]:
    """``n`` instructions drawn from :func:`instruction_strategy`, the same for the same seed."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as seeded
    out: List[str] = []
    k = 0
    while len(out) < n:          # hypothesis may stop short of max_examples; draw again, next seed

        @seeded(seed * 1000 + k)
        @settings(max_examples=n - len(out), database=None, phases=[Phase.generate], deadline=None,
                  suppress_health_check=list(HealthCheck))
        @given(instruction_strategy())
        def draw(text):
            out.append(text)

        draw()
        k += 1
    return out[:n]


# -- frames --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Part:
    topic: str
    kind: str          # an image encoding, "labels" or "pose"


@dataclass(frozen=True)
class FrameCase:
    """One malformed part, published with good ``companions`` under one stamp (the reader
    pairs its inputs by stamp: a part alone is never read)."""
    name: str
    part: Part
    fields: dict
    companions: Tuple[Part, ...]
    readers: Tuple[str, ...]        # nodes whose log must name the fault
    fault: str


def frame_groups(vision: str = "gt", depth: Optional[str] = None) -> Dict[str, List[Tuple[Part, ...]]]:
    """node -> its groups of inputs paired by stamp, in the graph's vision mode (the vision node
    in mode gt passes each input on alone)."""
    depth = depth or ("learned" if vision == "learned" else "gt")
    depth_topic = "camera/aligned_depth_to_color/image_raw" if depth == "sensor" else "camera/depth/image_raw"
    if vision == "gt":
        groups = [(Part(depth_topic, "32FC1"),), (Part("camera/instances/image_raw", "32SC1"),)]
    elif vision == "noisy":
        groups = [(Part("camera/depth/image_raw", "32FC1"), Part("camera/instances/image_raw", "32SC1"),
                   Part("camera/instances/labels", "labels"))]
    else:
        groups = [(Part("camera/color/image_raw", "rgb8"), Part("camera/pose", "pose"))
                  + ((Part(depth_topic, "32FC1"),) if depth != "learned" else ())]
    mapping = [(Part("perception/depth/image_raw", "32FC1"), Part("perception/instances/image_raw", "32SC1"),
                Part("perception/instances/labels", "labels"), Part("camera/pose", "pose"))]
    return {"vision": groups, "semantic_map": mapping}


def image_cases(encoding: str, width: int, height: int) -> List[Tuple[str, dict, str]]:
    """(what is wrong, Image fields, what the reader must say) for an input of ``encoding``
    and size ``width`` x ``height``."""
    bpp = BYTES[encoding]
    row, need = width * bpp, width * bpp * height
    good = dict(width=width, height=height, encoding=encoding, step=row, is_bigendian=0)
    half_w, half_h = max(1, width // 2), max(1, height // 2)
    return [
        ("data too short", dict(good, data=bytes(12)), f"{width}x{height} {encoding} needs {need} bytes, got 12"),
        ("no data", dict(good, data=b""), f"needs {need} bytes, got 0"),
        ("data too long", dict(good, data=bytes(need + 7)), f"needs {need} bytes, got {need + 7}"),
        ("empty image", dict(good, width=0, height=0, step=0, data=b""), f"image is 0x0, expected {width}x{height}"),
        ("wrong size", dict(good, width=half_w, height=half_h, step=half_w * bpp, data=bytes(half_w * bpp * half_h)),
         f"image is {half_w}x{half_h}, expected {width}x{height}"),
        ("huge size", dict(good, width=65536, height=65536, step=65536 * bpp, data=bytes(12)),
         f"image is 65536x65536, expected {width}x{height}"),
        ("step shorter than a row", dict(good, step=1, data=bytes(height)), f"step 1 is less than a row's {row} bytes"),
        ("unsupported encoding", dict(good, encoding="bgr16", data=bytes(need)), "unsupported encoding 'bgr16'"),
        ("empty encoding", dict(good, encoding="", data=bytes(need)), "unsupported encoding ''"),
        ("garbage encoding", dict(good, encoding="\u2603\x07" + "z" * 5000, data=bytes(need)), "unsupported encoding"),
        ("wrong encoding", dict(good, encoding=WRONG[encoding], data=bytes(need)),
         f"encoding '{WRONG[encoding]}', expected {encoding}"),
    ]


def good_part(kind: str, width: int, height: int) -> dict:
    """Fields of a well-formed part: a wall 1.5 m ahead, instances 1 and 2 (of known classes), a
    camera 1.5 m up looking 30 degrees down."""
    if kind == "labels":
        return {"labels": [{"id": 1, "class_name": "Apple", "score": 1.0},
                           {"id": 2, "class_name": "Bowl", "score": 1.0}]}
    if kind == "pose":
        q = rotation_to_quaternion(optical_rotation(0.0, 30.0))
        return {"pose": {"position": {"x": 0.0, "y": 0.0, "z": 1.5},
                         "orientation": dict(zip("xyz" "w", (float(v) for v in q)))}}
    v, u = np.mgrid[0:height, 0:width]
    pixels = {"32FC1": np.full((height, width), 1.5, "<f4"),
              "32SC1": ((u // 10 + v // 10) % 7 == 0) * (1 + (u > width // 2)).astype("<i4"),
              "mono8": np.full((height, width), 128, np.uint8),
              "rgb8": np.full((height, width, 3), 128, np.uint8)}[kind]
    return dict(width=width, height=height, encoding=kind, step=width * BYTES[kind], is_bigendian=0,
                data=pixels.tobytes())


def _label_cases() -> List[Tuple[str, dict, str]]:
    def one(name):
        return {"labels": [{"id": 1, "class_name": "Apple", "score": 1.0}, {"id": 2, "class_name": name, "score": 1.0}]}
    return [("empty class name", one(""), "class name ''"),
            ("class name with a space", one("Apple Sliced"), "class name 'Apple Sliced'"),
            ("class name not ascii", one("Äpfel☃"), "class name 'Äpfel☃'"),
            ("class name of control characters", one("\x1b[2J\x07"), "class name '\\x1b[2J\\x07'"),
            ("class name starting with a digit", one("3Apples"), "class name '3Apples'"),
            ("class name 5000 characters long", one("A" * 5000), "class name 'AAAA"),
            ("class name of the map's own layer", one("obstacles"), "class name 'obstacles'")]


def _pose_cases() -> List[Tuple[str, dict, str]]:
    q = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
    def pose(position, orientation):
        return {"pose": {"position": dict(zip("xyz", position)), "orientation": orientation}}
    return [("position NaN", pose((math.nan, 0.0, 1.5), q), "camera pose: position (nan, 0.0, 1.5)"),
            ("position infinite", pose((0.0, -math.inf, 1.5), q), "camera pose: position (0.0, -inf, 1.5)"),
            ("orientation zero", pose((0.0, 0.0, 1.5), {"x": 0.0, "y": 0.0, "z": 0.0, "w": 0.0}),
             "not a unit quaternion (norm 0)"),
            ("orientation not a unit quaternion", pose((0.0, 0.0, 1.5), {"x": 1.0, "y": 1.0, "z": 1.0, "w": 1.0}),
             "not a unit quaternion (norm 2)"),
            ("orientation NaN", pose((0.0, 0.0, 1.5), {"x": math.nan, "y": 0.0, "z": 0.0, "w": 1.0}),
             "orientation (nan, 0.0, 0.0, 1.0) not finite")]


def frame_cases(width: int, height: int, vision: str = "gt", depth: Optional[str] = None) -> List[FrameCase]:
    """Every malformed image kind once on every image input of the vision and map nodes, and
    bad labels and poses on the map's (and learned vision's) other inputs."""
    out = []
    for node, groups in frame_groups(vision, depth).items():
        for group in groups:
            for part in group:
                others = tuple(p for p in group if p != part)
                if part.kind == "labels":
                    cases = _label_cases()
                elif part.kind == "pose":
                    cases = _pose_cases()
                else:
                    cases = image_cases(part.kind, width, height)
                if part.kind in ("labels", "pose") and node == "vision":
                    continue          # images only: the map's cases below cover labels and poses
                out += [FrameCase(f"{part.topic}: {name}", part, fields, others, (node,), fault)
                        for name, fields, fault in cases]
    return out


def camera_info_cases(width: int, height: int) -> List[Tuple[str, dict, str]]:
    """(what is wrong, CameraInfo fields, what its readers must say): the latched camera_info
    the map and the controller project with."""
    f = width / 2 / math.tan(math.radians(30))
    k = [f, 0.0, (width - 1) / 2, 0.0, f, (height - 1) / 2, 0.0, 0.0, 1.0]
    good = dict(width=width, height=height, k=k, distortion_model="plumb_bob")
    dropped = "camera_info dropped: "
    return [("zero size", dict(good, width=0, height=0), dropped + "image size 0x0"),
            ("focal length zero", dict(good, k=[0.0] + k[1:4] + [0.0] + k[5:]), dropped + "focal length fx 0, fy 0"),
            ("focal length NaN", dict(good, k=[math.nan] + k[1:]), dropped + "focal length fx nan"),
            ("negative focal length", dict(good, k=[-f] + k[1:4] + [-f] + k[5:]), dropped + "focal length fx -"),
            ("principal point infinite", dict(good, k=k[:2] + [math.inf] + k[3:]), dropped + "principal point (inf")]


CAMERA_INFO_READERS = ("semantic_map", "controller")


# -- service requests ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Request:
    name: str                  # what is wrong, for the report
    fields: dict
    expect: dict = field(default_factory=dict)
    phase: str = "any"         # "unloaded": before any episode is loaded; "loaded": after one is


def uuid(rng: random.Random) -> dict:
    return {"uuid": bytes(rng.randrange(256) for _ in range(16))}


NOT_FOUND = {"success": False, "message": ""}

_SEEDED = "procedural/room/pick_and_place_simple/"


def _reset() -> List[Request]:
    unknown = {"success": False, "message": "unknown episode id"}
    ids = [("empty id", "", unknown), ("source only", "procedural", unknown),
           ("unknown task type", "procedural/room/no_such_task/0", unknown),
           ("negative seed", _SEEDED + "-1", unknown),
           ("superscript digit seed", _SEEDED + "\u00b2", unknown), ("5000-digit seed", _SEEDED + "9" * 5000, unknown),
           ("path outside", "../../../../etc/passwd", unknown), ("control characters", "\x07\x1b\x7f", unknown),
           ("100000 characters", "\u00fc" * 100_000, unknown),
           ("an ALFRED id without ALFRED", "pick_and_place_simple-Apple-None-Fridge-1/trial_T2019:0", unknown)]
    return [Request(f"episode id: {name}", {"episode_id": eid}, expect, "unloaded") for name, eid, expect in ids]


def _execute(width: int, height: int) -> List[Request]:
    unknown = {"success": False, "message": "unknown action"}
    out = [Request("an action before any episode", {"action": "MoveAhead"}, NOT_FOUND, "unloaded")]
    out += [Request(f"action: {name}", {"action": a}, unknown, "loaded")
            for name, a in (("empty", ""), ("lower case", "moveahead"), ("control characters", "\x07\x1b\x7f"),
                            ("10000 characters", "A" * 10000))]
    for name, mask, fault in image_cases("mono8", width, height):
        expect = {"success": False, "message": fault} if mask["width"] or mask["height"] else {"success": False}
        out.append(Request(f"mask: {name}", {"action": "PickupObject", "mask": mask}, expect, "loaded"))
    out.append(Request("interaction without a mask", {"action": "OpenObject"}, {"success": False}, "loaded"))
    return out


def _collocation(landmarks: List[str]) -> List[Request]:
    cases = [("no targets or landmarks", [], [], "non-empty"), ("no landmarks", ["Apple"], [], "non-empty"),
             ("no targets", [], landmarks, "non-empty"), ("empty name", [""], landmarks, "characters"),
             ("blank name", ["   "], landmarks, "characters"), ("101 characters", ["A" * 101], landmarks, "characters"),
             # (not NUL: a string ends at it on the wire, and "Ap" is a new name the model would score)
             ("control character in a name", ["Ap\x01ple"], landmarks, "non-printable"),
             ("newline in a name", ["Apple\n"], landmarks, "non-printable"),
             ("a landmark twice", ["Apple"], landmarks + landmarks[:1], "listed twice"),
             ("300 new targets", [f"Thing{i}" for i in range(300)], landmarks, "at most"),
             ("300 landmarks", ["Apple"], [f"Place{i}" for i in range(300)], "at most")]
    return [Request(name, {"targets": t, "landmarks": l}, {"success": False, "message": why})
            for name, t, l, why in cases]


def _oracle_collocation(landmarks: List[str]) -> List[Request]:
    """The simulator's ground-truth collocation: refused before an episode, and for bad names."""
    out = [Request("oracle before any episode", {"targets": ["Apple"], "landmarks": landmarks}, NOT_FOUND, "unloaded")]
    for name, t, l, why in (("no targets", [], landmarks, "non-empty"), ("no landmarks", ["Apple"], [], "non-empty"),
                            ("a name outside the vocabulary", ["Appel"], landmarks, "Apple"),
                            ("a control character in a landmark", ["Apple"], ["Fridge\x07"], "unknown"),
                            ("300 characters", ["A" * 300], landmarks, "unknown")):
        out.append(Request(f"oracle: {name}", {"targets": t, "landmarks": l}, {"success": False, "message": why},
                           "loaded"))
    out.append(Request("oracle: every landmark", {"targets": ["Apple", "Mug"], "landmarks": landmarks},
                       {"success": True}, "loaded"))
    return out


def _parse() -> List[Request]:
    return [Request("empty instruction, 1000-character episode id", {"instruction": "", "episode_id": "x" * 1000},
                    {"success": False, "message": "empty"}),
            Request("control characters only", {"instruction": "\x07\x1b\x7f"}, {"success": False, "message": "empty"})]


def _goals(rng: random.Random) -> List[Request]:
    """The action's send_goal; an accepted goal's result must come and say why it ended."""
    ended = {"accepted": True, "result.success": False, "result.reason": ""}
    same = uuid(rng)
    out = [Request(f"goal: {name}", {"goal_id": uuid(rng), "goal": {"instruction": text, "episode_id": eid}}, ended,
                   "unloaded")
           for name, text, eid in (("empty instruction", "", ""), ("control characters", "\x07\x1b\x7f", ""),
                                   ("20000 characters", "put " * 5000, "x" * 1000),
                                   ("no episode loaded", "put a washed apple in the fridge", "no/such/episode"))]
    out.append(Request("goal: first of one id", {"goal_id": same, "goal": {"instruction": ""}}, ended, "unloaded"))
    out.append(Request("goal: an id used before", {"goal_id": same, "goal": {"instruction": ""}}, {"accepted": False},
                       "unloaded"))
    return out


def _parameter_values(name: str) -> List[Tuple[str, dict]]:
    return [("unknown name", {"name": "no_such_parameter", "value": {"type": 3, "double_value": math.nan}}),
            ("empty name", {"name": "", "value": {"type": 1, "bool_value": True}}),
            ("name of control characters", {"name": "\x07\n..", "value": {"type": 2, "integer_value": 2 ** 63 - 1}}),
            ("unknown type", {"name": name, "value": {"type": 200}}),
            ("type not set", {"name": name, "value": {"type": 0}}),
            ("wrong type", {"name": name, "value": {"type": 4, "string_value": "yes"}}),
            ("infinite value of the wrong type", {"name": name, "value": {"type": 3, "double_value": math.inf}}),
            ("huge array", {"name": name, "value": {"type": 7, "integer_array_value": list(range(100_000))}})]


def _parameters(srv_type: str) -> List[Request]:
    names = [("no names", []), ("unknown", ["no_such_parameter"]), ("empty", [""]), ("control characters", ["\x07\n"]),
             ("10000 characters", ["p" * 10000]), ("known and unknown", ["use_sim_time", "no_such_parameter"])]
    base = srv_type.rsplit("/", 1)[-1]
    if base in ("GetParameters", "GetParameterTypes", "DescribeParameters"):
        return [Request(f"names: {n}", {"names": v}) for n, v in names]
    if base == "ListParameters":
        return [Request("prefixes: unknown, huge depth", {"prefixes": ["no.such", "", "\x07"], "depth": 2 ** 64 - 1}),
                Request("prefixes: 10000 characters", {"prefixes": ["p" * 10000], "depth": 0})]
    # use_sim_time: every node has it and may change it, so only a value that must be refused is sent
    refused = {"results.*.successful": False, "results.*.reason": ""}
    if base == "SetParameters":
        return [Request(f"parameter: {n}", {"parameters": [p]}, refused) for n, p in _parameter_values("use_sim_time")]
    if base == "SetParametersAtomically":
        return [Request(f"parameter: {n}", {"parameters": [p]}, {"result.successful": False, "result.reason": ""})
                for n, p in _parameter_values("use_sim_time")]
    return []


def _type_description() -> List[Request]:
    refused = {"successful": False, "failure_reason": ""}
    return [Request(name, {"type_name": t, "type_hash": h, "include_type_sources": True}, refused)
            for name, t, h in (("empty", "", ""), ("unknown type", "no_such/msg/Type", "RIHS01_" + "0" * 64),
                               ("malformed hash", "sensor_msgs/msg/Image", "RIHS01_zz"),
                               ("control characters", "\x07\n", "\x1b"))]


def service_requests(service: str, srv_type: str, width: int, height: int, landmarks: List[str],
                     seed: int = 0) -> Optional[List[Request]]:
    """The malformed requests for one service (its full name and type), or None when this
    module has none for it (the fuzz then says which service it could not test)."""
    rng = random.Random(f"{seed}:{service}")
    by_name = {"/sim/reset_episode": _reset, "/sim/execute_action": lambda: _execute(width, height),
               "/llm/collocation": lambda: _collocation(landmarks), "/language/parse": _parse,
               "/sim/oracle_collocation": lambda: _oracle_collocation(landmarks),
               "/follow_instruction/_action/send_goal": lambda: _goals(rng),
               "/follow_instruction/_action/cancel_goal": lambda: [
                   Request("cancel an unknown goal", {"goal_info": {"goal_id": uuid(rng)}}, {"return_code": 2}),
                   Request("cancel every goal before a time long past", {"goal_info": {"stamp": {"sec": 1}}})],
               "/follow_instruction/_action/get_result": lambda: [
                   Request("result of an unknown goal", {"goal_id": uuid(rng)}, {"status": 0})],
               # no fields: what can be wrong is the state they are called in
               "/sim/evaluate_episode": lambda: [Request("evaluate before any episode", {}, NOT_FOUND, "unloaded")],
               "/sim/publish_observation": lambda: [Request("publish before any episode", {}, NOT_FOUND, "unloaded")],
               "/semantic_map/reset": lambda: [Request("reset twice", {}, {"success": True}),
                                               Request("reset twice", {}, {"success": True})],
               "/semantic_map/save_png": lambda: [Request("picture of an empty map", {}, {"message": ""}, "unloaded")]}
    if service in by_name:
        return by_name[service]()
    if srv_type.startswith("rcl_interfaces/srv/"):
        return _parameters(srv_type) or None
    if srv_type == "type_description_interfaces/srv/GetTypeDescription":
        return _type_description()
    return None


# -- checking answers ----------------------------------------------------------------------------
def values(obj, path: str) -> list:
    """The values at ``path`` in an answer (attributes or dict keys; ``*``: every element)."""
    head, _, rest = path.partition(".")
    if obj is None:
        return [None]
    if head == "*":
        items = list(obj)
        return [v for item in items for v in (values(item, rest) if rest else [item])] if items else [None]
    value = getattr(obj, head, None) if not isinstance(obj, dict) else obj.get(head)
    return values(value, rest) if rest else [value]


def _shown(value) -> str:
    return repr(value[:120] if isinstance(value, str) else value)


def unmet(answer, expect: dict) -> List[str]:
    """What in ``answer`` does not meet ``expect``, one line each ([] when all does)."""
    out = []
    for path, want in expect.items():
        for got in values(answer, path):
            if isinstance(want, str):
                if not (isinstance(got, str) and (want in got if want else got.strip())):
                    wanted = f"a text with {want[:80]!r}" if want else "a message"
                    out.append(f"{path} is {_shown(got)}, expected {wanted}")
            elif got != want:
                out.append(f"{path} is {_shown(got)}, expected {want!r}")
    return out
