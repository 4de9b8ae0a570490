"""Rebuilding a known ALFRED trajectory, and the errors bad ids and bad files give."""
import json
import math
import shutil

import pytest
from alfred_fixtures import KNOWN, alfred_root

from prompter_sim_bridge.alfred import AlfredSource
from prompter_sim_bridge.episodes import EpisodeError


@pytest.fixture(scope="module")
def known():
    root = alfred_root()
    traj = json.loads((root / "json_2.1.0/valid_seen" / KNOWN / "traj_data.json").read_text())
    return traj, AlfredSource(root).load(KNOWN + ":1")


def test_start_pose(known):
    _, scene = known
    # init_action: x 0.25, z 1.0, rotation 90 (THOR +x), horizon 30.
    a = scene.agent
    assert (a.x, a.y, a.horizon_deg) == (0.25, 1.0, 30.0)
    assert math.isclose(a.yaw, 0.0, abs_tol=1e-9)


def test_receptacles_at_alfred_positions(known):
    _, scene = known
    dresser = scene.receptacle("Dresser|+02.68|00.00|+01.51")
    assert dresser is not None and dresser.cls == "Dresser"
    assert math.hypot(dresser.x - 2.68, dresser.y - 1.51) < 0.35
    safe = scene.receptacle("Safe|+02.70|+01.23|+01.77")
    assert safe is not None and safe.z > 1.0           # it stands on the dresser
    lamp = scene.object("DeskLamp|+02.76|+00.89|-03.32")
    assert lamp is not None and not lamp.is_on          # object_toggles: DeskLamp off


def test_objects_and_episode(known):
    traj, scene = known
    pickupable = [o for o in scene.objects if o.cls not in ("DeskLamp", "FloorLamp")]
    assert len(pickupable) == len(traj["scene"]["object_poses"])
    assert scene.object("AlarmClock|+02.69|+01.23|+01.40") is not None
    ep = scene.episode
    assert ep.id == KNOWN + ":1" and ep.task_type == "look_at_obj_in_light"
    assert (ep.object, ep.toggle, ep.sliced) == ("AlarmClock", "DeskLamp", False)
    assert ep.instruction == traj["turk_annotations"]["anns"][1]["task_desc"].strip()
    assert ep.expert_len == len(traj["plan"]["low_actions"]) and ep.room_type == "Bedroom"


def test_ids_follow_the_split_file():
    ids = AlfredSource(alfred_root()).ids("valid_seen")
    assert len(ids) == 820 and ids[0].endswith(":0") and ids[0].count("/") == 1


@pytest.mark.parametrize("bad", ["nope", "a/b:x", KNOWN, KNOWN.split("/")[0] + "/trial_X:0"])
def test_unknown_ids(bad):
    with pytest.raises(EpisodeError):
        AlfredSource(alfred_root()).load(bad)


def test_missing_key_names_file_and_key(tmp_path):
    src = alfred_root() / "json_2.1.0/valid_seen" / KNOWN / "traj_data.json"
    traj = json.loads(src.read_text())
    del traj["scene"]["init_action"]
    dst = tmp_path / "json_2.1.0/valid_seen" / KNOWN / "traj_data.json"
    dst.parent.mkdir(parents=True)
    dst.write_text(json.dumps(traj))
    shutil.copytree(alfred_root() / "splits", tmp_path / "splits")
    with pytest.raises(EpisodeError) as e:
        AlfredSource(tmp_path).load(KNOWN + ":0")
    assert str(dst) in str(e.value) and "scene.init_action" in str(e.value)


def test_no_root_is_a_clear_error():
    with pytest.raises(EpisodeError, match="alfred-root"):
        AlfredSource(None)


def test_a_kitchen_sink_is_sunk_into_its_counter():
    # Its rim is the counter's top (no wall above it hiding what lies in it) and the counter is
    # built around it.
    import pybullet as p

    from prompter_sim_bridge.world import builder
    task = "pick_two_obj_and_place-Spoon-None-CounterTop-23/trial_T20190908_065238_500229"
    scene = AlfredSource(alfred_root()).load(task + ":0")
    sink = next(r for r in scene.receptacles if r.cls == "SinkBasin")
    counter = next(c for c in scene.receptacles if c.cls == "CounterTop" and builder._holes(c, scene))
    assert math.isclose(builder.recep_size(sink)[2], counter.z + builder.recep_size(counter)[2], abs_tol=1e-3)
    assert builder.surface(sink).z < counter.z + builder.recep_size(counter)[2] - 0.05
    client = p.connect(p.DIRECT)
    try:
        built = builder.build(client, scene)
        x, y = sink.x, sink.y                       # nothing of the counter above the basin's floor there
        hits = p.rayTest((x, y, 2.0), (x, y, 0.0), physicsClientId=client)[0]
        assert hits[0] != built.body_of[counter.id]
    finally:
        p.disconnect(client)


def test_twin_cabinets_stand_side_by_side():
    # FloorPlan402's double-door cabinets are ids 3 cm apart: rebuilt, they share their joint
    # footprint instead of one box inside the other hiding its contents.
    from prompter_sim_bridge.world import builder
    task = "pick_two_obj_and_place-SprayBottle-None-Toilet-402/trial_T20190910_222914_814642"
    scene = AlfredSource(alfred_root()).load(task + ":0")
    a, b = scene.receptacle("Cabinet|-01.03|+00.36|+04.63"), scene.receptacle("Cabinet|-01.06|+00.36|+04.63")
    fa, fb = builder.footprint(a), builder.footprint(b)
    overlap_x = min(fa[2], fb[2]) - max(fa[0], fb[0])
    assert overlap_x <= 1e-6 and a.hinge != b.hinge      # side by side, doors opening apart
    assert fb[0] < fa[0]                                 # -01.06 is the one further along -x


def test_what_the_expert_picks_up_is_in_its_view():
    # Its line of sight from THOR's camera crosses no other receptacle's box.
    from prompter_sim_bridge.alfred import sightlines
    from prompter_sim_bridge.world import builder
    task = "pick_and_place_simple-Watch-None-SideTable-222/trial_T20190909_051800_233558"
    root = alfred_root()
    scene = AlfredSource(root).load(task + ":0")
    traj = json.loads(next((root / "json_2.1.0/valid_seen").glob(task + "/traj_data.json")).read_text())
    lines = sightlines.expert_lines(traj, {o.id: o for o in scene.objects})
    assert lines
    for oid, line in lines:
        keep = scene.object(oid).parent
        for r in scene.receptacles:
            if r.id != keep and builder.recep_spec(r.cls).get("build", "box") == "box":
                assert sightlines.crossing(line, sightlines._box(r)) is None, (oid, r.id)
