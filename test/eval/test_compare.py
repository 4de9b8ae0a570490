"""prompter-benchmark-compare: runs side by side, refusing what is not a run, flagging runs
over different episode sets."""
import json

from prompter_eval import compare
from prompter_sim_bridge import metrics


def _run(root, name, records, sets):
    d = root / name
    d.mkdir()
    summary = {"config": {"scenes": "alfred", "split": "valid_seen", "sets": sets, "params": None,
                          "episodes": len(records)}, "overall": metrics.summarize(records)}
    (d / "summary.json").write_text(json.dumps(summary))
    (d / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return str(d)


def _episode(ok, reason=""):
    return {"episode": "e", "success": ok, "conditions_met": int(ok), "conditions_total": 1, "steps": 20,
            "expert_steps": 10, "reason": reason}


def test_two_runs_get_a_row_each_with_their_failure_modes(tmp_path, capsys):
    a = _run(tmp_path, "default", [_episode(True), _episode(False, "searched everywhere for Pan")], {})
    b = _run(tmp_path, "uniform", [_episode(True), _episode(True)], {"search": "uniform"})
    assert compare.main([a, b, "--chart", str(tmp_path / "c.png"), "--out", str(tmp_path / "c.md")]) == 0
    out = capsys.readouterr().out
    assert "| default | 50.00 | 50.00 | 25.00 | 25.00 | 2 | goal object not found 1 | defaults |" in out
    assert "| uniform | 100.00 | 100.00 | 50.00 | 50.00 | 2 | - | search=uniform |" in out
    assert "different episode sets" not in out
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    assert "c.png" in (tmp_path / "c.md").read_text()


def test_runs_over_different_sets_are_flagged_and_a_non_run_is_refused(tmp_path, capsys):
    a = _run(tmp_path, "a", [_episode(True)], {})
    b = _run(tmp_path, "b", [_episode(True), _episode(True)], {})
    assert compare.main([a, b, "--chart", str(tmp_path / "c.png")]) == 0
    assert "different episode sets" in capsys.readouterr().out
    empty = tmp_path / "empty"
    empty.mkdir()
    assert compare.main([a, str(empty)]) == 2
    assert "no summary.json" in capsys.readouterr().err
    (empty / "summary.json").write_text("{not json")
    assert compare.main([a, str(empty)]) == 2
    assert "not a benchmark summary" in capsys.readouterr().err
