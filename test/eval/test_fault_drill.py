"""The fault drill's accounting (the drill itself is scripts/fault_drill.sh, ~10 minutes): it
finds the graph's node processes and says when an episode is lost, doubled or blamed on a node
nobody killed."""
from __future__ import annotations

import os
import subprocess

from prompter_eval.fault_drill import check, graph_nodes

IDS = ["a/0", "b/0", "c/0"]
KILLS = [{"t": 20.0, "node": "controller", "domain": "100"}]


def _ok(eid, **more):
    return {"episode": eid, "success": True, "domain": 100, **more}


def test_a_complete_run_with_its_killed_episode_named_passes():
    err = "follow_instruction: controller exited with -9: === controller started ==="
    assert check([_ok("a/0"), _ok("b/0", success=False, error=err), _ok("c/0")], IDS, KILLS) == []


def test_lost_doubled_and_misblamed_episodes_are_each_named():
    records = [_ok("a/0"), _ok("a/0"), _ok("x/0"),
               _ok("b/0", success=False, error="sim/reset_episode: no answer within 120 s"),
               {**_ok("c/0", success=False, error="controller exited with -9"), "domain": 101}]
    problems = check(records, IDS, KILLS)
    assert "a/0 is recorded 2 times" in problems and "x/0 is not an episode of the run" in problems
    assert any(p.startswith("b/0: run error names no node") for p in problems)
    assert any(p.startswith("c/0: run error names no node") for p in problems)   # another graph's kill
    assert check([_ok("a/0")], IDS, KILLS) == ["b/0 is missing", "c/0 is missing"]


def test_graph_nodes_finds_a_node_process_and_its_domain():
    child = subprocess.Popen(["bash", "-c", "exec -a /opt/lib/prompter_controller/controller sleep 30"],
                             env={**os.environ, "ROS_DOMAIN_ID": "77"})
    try:
        import time
        deadline = time.monotonic() + 5
        while not graph_nodes(os.getpid()) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert graph_nodes(os.getpid()) == [(child.pid, "controller", "77")]
    finally:
        child.kill()
        child.wait()
