"""prompter-inprocess: the same episodes through the cores without DDS, the benchmark's line."""
import json

from prompter_eval.compare import load
from prompter_eval.inprocess import main


def test_episodes_in_process_print_the_benchmark_line_and_write_a_comparable_run(tmp_path, capsys):
    out = tmp_path / "uniform"
    assert main(["--episodes", "1", "--set", "search=uniform", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("episode procedural/room/pick_and_place_simple/0: success 1")
    assert lines[-2].startswith("agent steps/s in process: ")
    assert lines[-1].startswith("SR 100.00 GC 100.00") and lines[-1].endswith("(1 episodes)")
    record = json.loads((out / "episodes.jsonl").read_text())
    assert record["success"] and record["task_type"] == "pick_and_place_simple"
    # the benchmark's layout: prompter-benchmark-compare puts it beside graph runs
    run = load(str(out))
    assert run["overall"]["SR"] == 100.0 and run["config"]["sets"] == {"search": "uniform"}
    assert run["config"]["runner"] == "prompter-inprocess"


def test_a_switch_the_cores_cannot_honour_is_refused(capsys):
    assert main(["--set", "vision=noisy"]) == 2
    assert "vision=noisy is not in process" in capsys.readouterr().err
    assert main(["--set", "noise_strength=0.3"]) == 2
    assert "not in process: noise_strength" in capsys.readouterr().err


def test_an_instruction_the_parser_does_not_understand_is_refused_before_any_action():
    """min_confidence (0.08 by default): German gets no guess carried out; English still runs."""
    import copy
    from prompter_common.profile import load_profile
    from prompter_controller.policy import PolicyParams
    from prompter_eval.inprocess import run
    from prompter_perception.language.parser import LearnedParser
    from prompter_sim_bridge import episodes
    from prompter_common.switches import SWITCHES

    assert float(SWITCHES["min_confidence"].default) == 0.08
    parser, profile = LearnedParser(), load_profile("alfred_agent")   # threads=1 would pin torch for the session
    params = PolicyParams(search="uniform", min_confidence=0.08)
    scene = copy.deepcopy(episodes.make_source("procedural").load("procedural/room/pick_and_place_simple/0"))
    scene.episode.instruction = "Bring den Wecker zum Bett und leg ihn dort ab."
    german = run(scene, profile, params, parser=parser)
    assert german["reason"].startswith("instruction not understood (parse confidence 0.0")
    assert german["steps"] == 0 and not german["success"]
    scene = episodes.make_source("procedural").load("procedural/room/pick_and_place_simple/0")
    english = run(scene, profile, params, parser=parser, max_steps=5)
    assert not english["reason"].startswith("instruction not understood") and english["steps"] == 5
