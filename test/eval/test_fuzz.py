"""prompter-fuzz: bad instructions, frames and requests over DDS to a launched graph; no node
dies, no request goes unanswered, and each fault is named in an answer or the reader's log."""
import math
import os

import pytest

from prompter_common.ros import domains
from prompter_eval import fuzz
from prompter_eval import fuzz_cases as F


def test_the_same_seed_draws_the_same_instructions():
    drawn = F.instructions(40, seed=3)
    assert len(drawn) == 40 and drawn == F.instructions(40, seed=3)
    assert drawn != F.instructions(40, seed=4)
    assert any(not any(c.isalnum() for c in t) for t in drawn)       # no letters at all
    assert any(len(t) > 4000 for t in drawn)                         # past what the parser reads


def test_every_image_input_gets_every_malformed_kind():
    cases = F.frame_cases(300, 300)
    kinds = {name for name, _f, _fault in F.image_cases("32FC1", 300, 300)}
    for topic in ("camera/depth/image_raw", "camera/instances/image_raw", "perception/depth/image_raw",
                  "perception/instances/image_raw"):
        assert {c.name.split(": ", 1)[1] for c in cases if c.part.topic == topic} == kinds
    short = next(c for c in cases if c.name == "camera/depth/image_raw: data too short")
    assert short.readers == ("vision",) and short.fault == "300x300 32FC1 needs 360000 bytes, got 12"
    pose = next(c for c in cases if c.part.topic == "camera/pose")
    assert {p.topic for p in pose.companions} == {"perception/depth/image_raw", "perception/instances/image_raw",
                                                  "perception/instances/labels"}


def test_expectations_read_answers():
    class Result:
        successful, reason = False, "parameter 'x' is not declared"
    answer = {"results": [Result()], "success": False, "message": "unknown action 'A'"}
    assert F.unmet(answer, {"results.*.successful": False, "results.*.reason": "", "message": "unknown"}) == []
    assert F.unmet(answer, {"success": True}) == ["success is False, expected True"]
    assert F.unmet({"results": []}, {"results.*.reason": ""}) == ["results.*.reason is None, expected a message"]
    assert F.unmet({"message": " "}, {"message": ""}) == ["message is ' ', expected a message"]
    assert math.isnan(F._pose_cases()[0][1]["pose"]["position"]["x"])


@pytest.mark.graph
@pytest.mark.slow
@pytest.mark.timeout(300)
def test_the_fuzz_finds_no_crash(tmp_path):
    lines = []
    report = fuzz.run(60, seed=0, log_dir=str(tmp_path), timeout=15.0, say=lines.append)
    said = "\n".join(lines)
    assert report.died is None, said
    assert report.ok, said
    assert report.instructions == 60
    assert report.images == len(F.frame_cases(300, 300)) + len(F.camera_info_cases(300, 300))
    assert report.services >= 6 * 7 + 11          # each node's 7 rclpy services, and the graph's own
    # where a person would look: the answers and the reader's log say what was wrong
    assert "/sim/execute_action: 17 of 17 answered" in said
    vision = (tmp_path / "vision.log").read_text()
    assert "camera/depth/image_raw: frame dropped: 300x300 32FC1 needs 360000 bytes, got 360007" in vision
    mapping = (tmp_path / "semantic_map.log").read_text()
    assert "class name 'Apple Sliced' is not a ROS name" in mapping
    assert "camera_info dropped: focal length fx nan" in mapping
    # and it leaves the domain as it found it (a leaked action client kept its node's name there)
    domains.require_free([int(os.environ["ROS_DOMAIN_ID"])], patience_s=0)
