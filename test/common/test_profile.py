"""Robot profiles: every shipped profile loads, and each kind of bad file fails with one clear line."""
from pathlib import Path

import pytest

from prompter_common.profile import ProfileError, load_profile, profiles_dir

SHIPPED = sorted(p.stem for p in profiles_dir().glob("*.yaml"))
GOOD = (profiles_dir() / "alfred_agent.yaml").read_text()


def test_the_paper_agent_and_two_real_robots_ship():
    assert "alfred_agent" in SHIPPED
    assert len(SHIPPED) >= 3


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_profile_loads_by_name(name):
    profile = load_profile(name)
    assert profile.name == name  # the file name is how a profile is asked for
    assert Path(profile.source).name == f"{name}.yaml"
    cam = profile.camera
    assert cam.horizon_min_deg <= 0 <= cam.horizon_max_deg  # every robot can look level
    assert profile.arm.reach > profile.base.radius  # it can reach past its own bumper


def test_alfred_agent_values_are_the_papers():
    p = load_profile("alfred_agent")
    assert (p.base.radius, p.base.step, p.base.rotation_deg) == (0.20, 0.25, 90)
    assert (p.camera.width, p.camera.height_px, p.camera.hfov_deg) == (300, 300, 60)
    assert p.camera.vfov_deg == pytest.approx(60)
    assert p.interaction.deforming_actions == ["OpenObject"]


def _swap(old, new):
    assert old in GOOD, old  # the edit must really change the file
    return GOOD.replace(old, new)


BAD = {
    "unknown_key": (_swap("{reach: 1.5}", "{reach: 1.5, speed: 3}"), "arm.speed"),
    "missing_key": (_swap("{radius: 0.20, step", "{step"), "base.radius"),
    "string_radius": (_swap("radius: 0.20", 'radius: "0.20"'), "base.radius"),
    "negative_radius": (_swap("radius: 0.20", "radius: -0.2"), "base.radius"),
    "infinite_radius": (_swap("radius: 0.20", "radius: .inf"), "base.radius"),
    "horizon_min_above_max": (_swap("horizon_min_deg: -30", "horizon_min_deg: 70"), "camera.horizon_max_deg"),
    "zero_reach": (_swap("reach: 1.5", "reach: 0"), "arm.reach"),
    "unknown_deforming_action": (_swap("[OpenObject]", "[OpenObject, OpenDoor]"),
                                 "interaction.deforming_actions"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_profile_is_one_line_naming_file_and_field(tmp_path, case):
    text, field = BAD[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text)
    with pytest.raises(ProfileError) as err:
        load_profile(path)
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {field}: "), msg


def test_messages_say_what_is_wrong(tmp_path):
    def message(case):
        path = tmp_path / f"{case}.yaml"
        path.write_text(BAD[case][0])
        with pytest.raises(ProfileError) as err:
            load_profile(path)
        return str(err.value)

    assert message("unknown_key").endswith("unknown key")
    assert message("missing_key").endswith("missing required key")
    assert "'0.20'" in message("string_radius")
    assert "-0.2" in message("negative_radius")
    assert "OpenDoor" in message("unknown_deforming_action")


@pytest.mark.parametrize("text, where", [
    (_swap("{reach: 1.5}", "{reach: 1.5"), "at line "),   # unclosed flow mapping
    (GOOD.replace("name: alfred_agent", "name: alfred\x07agent"), "malformed YAML"),  # reader error
])
def test_malformed_yaml_is_one_line_naming_file(tmp_path, text, where):
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    with pytest.raises(ProfileError) as err:
        load_profile(path)
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: malformed YAML") and where in msg, msg


@pytest.mark.parametrize("text", ["", "- a list\n", "just a string\n"])
def test_a_file_that_is_not_a_mapping_is_rejected(tmp_path, text):
    path = tmp_path / "odd.yaml"
    path.write_text(text)
    with pytest.raises(ProfileError, match="expected a mapping"):
        load_profile(path)


def test_a_binary_file_is_one_line_not_a_traceback(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00")
    with pytest.raises(ProfileError) as err:
        load_profile(path)
    assert str(err.value) == f"{path}: not a text file (a profile is YAML)"


def test_unknown_profile_name_lists_the_known_ones():
    with pytest.raises(ProfileError) as err:
        load_profile("no_such_robot")
    assert "alfred_agent" in str(err.value)


def test_an_int_where_a_float_belongs_is_fine(tmp_path):
    path = tmp_path / "ints.yaml"
    path.write_text(_swap("reach: 1.5", "reach: 2"))
    assert load_profile(path).arm.reach == 2.0
