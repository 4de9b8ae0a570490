"""prompter-benchmark: episodes through the real graph, results written as they finish, resumable."""
import json
import os

import pytest

from prompter_common.ros import domains
from prompter_eval import benchmark, compare
from prompter_eval.run_log import RunLog

IDS = ["procedural/room/pick_and_place_simple/1", "procedural/room/look_at_obj_in_light/0"]


def image_frame(seen):
    return seen["/camera/color/image_raw"].header.frame_id


def _args(tmp_path, *more):
    ids = tmp_path / "ids.txt"
    ids.write_text("\n".join(IDS) + "\n")
    return ["--ids", str(ids), "--out", str(tmp_path / "out"), "--domain-base", os.environ["ROS_DOMAIN_ID"], *more]


@pytest.mark.graph
@pytest.mark.slow
@pytest.mark.timeout(300)
def test_benchmark_writes_every_episode_once_and_resumes(tmp_path, capsys):
    assert benchmark.main(_args(tmp_path, "--record")) == 0
    domains.require_free([int(os.environ["ROS_DOMAIN_ID"])], patience_s=0)   # the run left no node behind
    out = capsys.readouterr().out.strip().splitlines()
    lines = (tmp_path / "out" / "episodes.jsonl").read_text().splitlines()
    records = [json.loads(t) for t in lines]
    assert [r["episode"] for r in records] == IDS
    assert all(r["success"] and r["conditions_met"] == r["conditions_total"] > 0 for r in records), records
    assert out[-1].startswith("SR 100.00 GC 100.00 PLWSR ") and out[-1].endswith("(2 episodes)")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["overall"]["n"] == 2
    assert set(summary["by_task_type"]) == {"pick_and_place_simple", "look_at_obj_in_light"}
    assert "| all | 100.00 | 100.00 |" in (tmp_path / "out" / "report.md").read_text()
    assert all(r["plan_correct"] and r["failure_mode"] is None for r in records)   # oracle language
    # every episode's final map is kept, and the report shows the best one
    assert all((tmp_path / "out" / r["map"]).read_bytes()[:4] == b"\x89PNG" for r in records)
    assert "### best: " in (tmp_path / "out" / "report.md").read_text()
    # --record: each episode's topics in an MCAP file whose schemas decode every message
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    for r in records:
        seen = {}
        with open(tmp_path / "out" / "recordings" / (r["map"][5:-4] + ".mcap"), "rb") as f:
            for _schema, channel, _message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]) \
                    .iter_decoded_messages():
                seen.setdefault(channel.topic, decoded)
        assert {"/camera/color/image_raw", "/agent/pose", "/semantic_map/obstacles", "/controller/status",
                "/tf", "/tf_static", "/odom", "/camera/color/camera_info"} <= set(seen)
        # what Foxglove needs to place the camera: the frames down to the images' own
        assert seen["/tf_static"].transforms[0].child_frame_id == image_frame(seen)
        image, grid = seen["/camera/color/image_raw"], seen["/semantic_map/obstacles"]
        assert len(image.data) == image.height * image.step > 0 and image.encoding == "rgb8"
        assert len(grid.data) == grid.info.width * grid.info.height > 0
    # this run beside another configuration's: a row each, and the chart
    other = tmp_path / "random"
    other.mkdir()
    (other / "summary.json").write_text(json.dumps({**summary, "config": {**summary["config"],
                                                                         "sets": {"search": "random"}}}))
    assert compare.main([str(tmp_path / "out"), str(other), "--chart", str(tmp_path / "c.png")]) == 0
    table = capsys.readouterr().out
    assert "| out | 100.00 | 100.00 |" in table and "| random |" in table and "search=random" in table
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    # Run again without --resume: refused, nothing lost; with --resume: nothing to do, nothing duplicated.
    assert benchmark.main(_args(tmp_path)) == 2
    assert "--resume" in capsys.readouterr().err
    assert benchmark.main(_args(tmp_path, "--resume")) == 0
    assert (tmp_path / "out" / "episodes.jsonl").read_text().splitlines() == lines


def test_worker_domains_stay_within_the_range_ros_allows(capsys, monkeypatch):
    import argparse
    monkeypatch.delenv("PROMPTER_DOMAIN_BASE", raising=False)
    ap = argparse.ArgumentParser(prog="prompter-benchmark")
    assert benchmark._domain_base(ap, None, 2) == 100          # 100, 101
    assert benchmark._domain_base(ap, None, 3) == 99           # not 102
    with pytest.raises(SystemExit):
        benchmark._domain_base(ap, 100, 3)                     # asked for: refused in one line
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "100..102" in err and "0..101" in err


class _Bar:
    def update(self, n):
        pass

    def set_postfix_str(self, s):
        pass


@pytest.mark.graph
@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_killed_controller_marks_its_episode_and_the_run_goes_on(tmp_path):
    import argparse
    import queue
    import threading
    import time

    from prompter_common.launch import node_parameters
    # 283 steps at 90db8ff (about 20 s on the graph), so the kill 3 s in lands mid-episode; the
    # two-object room used before took 42 steps with the statements prior and could end first
    long_one = "procedural/room/pick_heat_then_place_in_recep/2"
    args = argparse.Namespace(out=str(tmp_path), instructions="goal", timeout=120.0,
                              domains=[int(os.environ["ROS_DOMAIN_ID"])], record=False, record_topics=[])
    todo = queue.Queue()
    for eid in (long_one, IDS[0]):
        todo.put(eid)
    results = RunLog(tmp_path, {})
    worker = benchmark.Worker(0, node_parameters(None, {}, {"sim_bridge": {"scenes": "procedural"}}), todo, results,
                              args, _Bar(), threading.Event())
    worker.start()
    deadline = time.monotonic() + 120
    while worker.current != long_one and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(3.0)                                  # reset done, the controller is following
    worker.graph.procs["controller"].kill()
    worker.join(timeout=240)
    assert not worker.is_alive() and worker.failure is None
    first, second = results.records
    assert first["episode"] == long_one and not first["success"]
    assert "controller exited" in first["error"] and first["conditions_total"] > 0 and first["expert_steps"] > 0
    assert second["episode"] == IDS[0] and second["success"]     # on the restarted graph
    # the killed graph's log is kept above the restarted one's
    assert (tmp_path / "logs" / "worker-0" / "controller.log").read_text().count("=== controller started") == 2


@pytest.mark.graph
@pytest.mark.slow
@pytest.mark.timeout(300)
def test_interrupted_then_resumed_has_every_episode_exactly_once(tmp_path):
    import signal
    import subprocess
    import sys
    import time
    ids = tmp_path / "ids.txt"
    ids.write_text("\n".join(IDS + ["procedural/room/pick_and_place_simple/0"]) + "\n")
    cmd = [sys.executable, "-m", "prompter_eval.benchmark", "--ids", str(ids), "--out", str(tmp_path / "out"),
           "--domain-base", os.environ["ROS_DOMAIN_ID"]]
    # started the way a script backgrounds it (SIGINT ignored): a plain kill still stops it cleanly
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    results = tmp_path / "out" / "episodes.jsonl"
    deadline = time.monotonic() + 150
    while not (results.exists() and results.read_text().strip()) and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err[-2000:]
    assert "--resume" in err
    done = len(results.read_text().splitlines())
    assert 1 <= done < 3
    resumed = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=200)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    episodes = [json.loads(t)["episode"] for t in results.read_text().splitlines()]
    assert sorted(episodes) == sorted(IDS + ["procedural/room/pick_and_place_simple/0"])
