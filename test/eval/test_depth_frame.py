"""prompter-depth-frame: one frame's depth three ways, with the error each makes."""
import re

from prompter_eval.depth_frame import main


def test_the_depth_camera_errs_far_less_than_the_network_and_has_holes(tmp_path, capsys):
    out = tmp_path / "frame.png"
    assert main(["--episode", "procedural/Kitchen/0", "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    text = capsys.readouterr().out
    camera, network = (float(x) for x in re.findall(r"AbsRel (\d\.\d+)", text))
    holes = int(re.search(r"(\d+)% no return", text).group(1))
    assert camera < 0.02 < network and 0 < holes < 50


def test_an_unknown_episode_is_one_line_and_exit_2(capsys):
    assert main(["--episode", "nope/x"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
