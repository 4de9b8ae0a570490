"""``prompter-benchmark --engine ray`` on a local Ray instance: the same per-episode outcomes as
the local engine, and an actor killed mid-episode costs nothing but a rerun of that episode."""
from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest

from prompter_eval import benchmark

IDS = ["procedural/room/pick_and_place_simple/0", "procedural/room/look_at_obj_in_light/0",
       "procedural/room/pick_and_place_simple/1"]


def _records(out: Path):
    return {r["episode"]: r for r in map(json.loads, (out / "episodes.jsonl").read_text().splitlines())}


def _running_actor(timeout: float) -> int:
    """The pid of a Ray actor process of ours in the middle of an episode."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for p in Path("/proc").iterdir():
            try:
                if p.name.isdigit() and (p / "cmdline").read_bytes().startswith(b"ray::GraphActor.run"):
                    return int(p.name)
            except OSError:
                continue
        time.sleep(0.2)
    raise AssertionError("no actor ran an episode")


@pytest.mark.graph
@pytest.mark.slow
@pytest.mark.timeout(480)
def test_ray_actors_give_the_local_outcomes_and_a_killed_actor_loses_nothing(tmp_path, capsys):
    ids = tmp_path / "ids.txt"
    ids.write_text("\n".join(IDS) + "\n")
    local, ray = tmp_path / "local", tmp_path / "ray"
    base = ["--ids", str(ids), "--domain-base", os.environ["ROS_DOMAIN_ID"]]
    assert benchmark.main(base + ["--out", str(local)]) == 0
    killed = []

    def kill_one():                               # once the first record is in, an actor dies mid-episode
        results = ray / "episodes.jsonl"
        deadline = time.monotonic() + 240
        while not (results.exists() and results.read_text().strip()) and time.monotonic() < deadline:
            time.sleep(0.2)
        pid = _running_actor(120)
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    killer = threading.Thread(target=kill_one, daemon=True)
    killer.start()
    assert benchmark.main(base + ["--out", str(ray), "--engine", "ray", "--workers", "2"]) == 0
    killer.join(timeout=5)
    err = capsys.readouterr().err
    assert killed and "runs again on a fresh actor" in err, err[-3000:]
    got, want = _records(ray), _records(local)
    assert sorted(got) == sorted(IDS) and len((ray / "episodes.jsonl").read_text().splitlines()) == len(IDS)
    assert not any(r.get("error") for r in got.values())
    for eid in IDS:                               # gt vision: the same episode plays out the same way
        assert (got[eid]["success"], got[eid]["steps"], got[eid]["conditions_met"]) == \
            (want[eid]["success"], want[eid]["steps"], want[eid]["conditions_met"]), eid
        assert (ray / got[eid]["map"]).read_bytes()[:4] == b"\x89PNG"   # pictures came back from the actor
