"""A run's folder loses nothing: records fsynced as written, a line cut by a crash cut off before
the next is appended, a different run never resumed into, someone else's folder never written."""
import json
import os

import pytest

from prompter_eval import inprocess
from prompter_eval.run_log import RECORDS, RunError, RunLog, describe

RUN = describe("test", "procedural", "rooms", ["a", "b", "c"], {"vision": "gt"})


def test_every_record_is_on_disk_when_add_returns(tmp_path, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: synced.append(fd) or real(fd))
    log = RunLog(tmp_path, RUN)
    synced.clear()
    log.add({"episode": "a", "success": True})
    assert len(synced) == 1
    assert [json.loads(t) for t in (tmp_path / RECORDS).read_text().splitlines()] == [{"episode": "a", "success": True}]


def test_a_line_cut_by_a_crash_is_cut_off_and_the_next_record_starts_clean(tmp_path):
    RunLog(tmp_path, RUN).add({"episode": "a", "success": True})
    with open(tmp_path / RECORDS, "a") as f:
        f.write('{"episode": "b", "succ')                      # the crash, mid-write
    log = RunLog(tmp_path, RUN, resume=True)
    assert log.torn and log.done == {"a"}
    log.add({"episode": "b", "success": False})
    log = RunLog(tmp_path, RUN, resume=True)                   # a second resume: both episodes still there
    assert not log.torn and [r["episode"] for r in log.records] == ["a", "b"]


def test_resume_refuses_another_configuration_and_names_the_difference(tmp_path):
    RunLog(tmp_path, RUN).add({"episode": "a", "success": True})
    other = {**RUN, "sets": {"vision": "learned"}}
    with pytest.raises(RunError, match=r"sets: vision=gt -> learned") as e:
        RunLog(tmp_path, other, resume=True)
    assert "\n" not in str(e.value)
    with pytest.raises(RunError, match=r"episodes: 3 -> 3, first different at 2"):
        RunLog(tmp_path, {**RUN, "episodes": ["a", "x", "c"]}, resume=True)
    with pytest.raises(RunError, match="--resume"):            # the same run, not resumed: refused too
        RunLog(tmp_path, RUN)
    assert RunLog(tmp_path, RUN, resume=True).done == {"a"}   # nothing was lost by the refusals


@pytest.mark.parametrize("what", ["file", "someone's folder", "foreign line"])
def test_what_is_not_a_run_of_ours_is_refused_in_one_line_and_left_as_it_was(tmp_path, what):
    if what == "file":
        out = tmp_path / "results.txt"
        out.write_text("mine")
    elif what == "someone's folder":
        out = tmp_path
        (out / "report.md").write_text("mine")
    else:
        out = tmp_path
        RunLog(out, RUN)
        (out / RECORDS).write_text('{"foo": 1}\n')
    before = {p: p.read_bytes() for p in ([out] if out.is_file() else out.iterdir())}
    with pytest.raises(RunError) as e:
        RunLog(out, RUN, resume=True)
    assert "\n" not in str(e.value)
    assert {p: p.read_bytes() for p in before} == before


def test_retry_errors_runs_the_run_error_episodes_again_and_keeps_each_once(tmp_path):
    log = RunLog(tmp_path, RUN)
    log.add({"episode": "a", "success": True})
    log.add({"episode": "b", "success": False, "error": "controller exited (-9)"})
    log = RunLog(tmp_path, RUN, resume=True, retry_errors=True)
    assert log.done == {"a"}
    log.add({"episode": "b", "success": True})
    assert [json.loads(t)["episode"] for t in (tmp_path / RECORDS).read_text().splitlines()] == ["a", "b"]


def test_the_in_process_runner_resumes_instead_of_overwriting(tmp_path, capsys):
    ids = tmp_path / "ids.txt"
    ids.write_text("procedural/room/pick_and_place_simple/1\nprocedural/room/look_at_obj_in_light/0\n")
    out = tmp_path / "out"
    args = ["--ids", str(ids), "--out", str(out), "--set", "language=oracle"]
    assert inprocess.main(args) == 0
    first = (out / RECORDS).read_text()
    assert inprocess.main(args) == 2 and "--resume" in capsys.readouterr().err
    assert inprocess.main(args + ["--resume"]) == 0
    assert (out / RECORDS).read_text() == first                 # nothing to do, nothing rewritten
    assert "(2 episodes)" in capsys.readouterr().out
