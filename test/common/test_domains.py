"""The runners' ROS domains: a domain holding someone's nodes is never given a second graph, and
the runners' own participants discover on this machine only."""
from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
import rclpy

from prompter_common.ros import domains

SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.fixture
def someone_else():
    """A node of another program in this test's domain."""
    d = int(os.environ["ROS_DOMAIN_ID"])
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=d)
    node = rclpy.create_node("someone_else", context=ctx)
    yield d
    node.destroy_node()
    ctx.try_shutdown()


def test_a_domain_in_use_is_named_refused_and_skipped(someone_else, monkeypatch):
    d = someone_else
    assert domains.occupants([d]) == {d: ["/someone_else"]}
    with pytest.raises(domains.DomainBusy, match=rf"ROS domain {d} is in use by /someone_else"):
        domains.require_free([d], patience_s=0)
    got = domains.allocate(2, d)
    assert d not in got and len(got) == 2 and all(0 <= g <= domains.MAX_DOMAIN for g in got)


def test_the_benchmark_refuses_a_busy_domain_before_it_writes_anything(someone_else, tmp_path, capsys, monkeypatch):
    from prompter_eval import benchmark
    monkeypatch.setattr(domains, "LEASE_S", 0.0)
    out = tmp_path / "out"
    code = benchmark.main(["--scenes", "procedural", "--episodes", "1", "--out", str(out),
                           "--domain-base", str(someone_else)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and f"ROS domain {someone_else} is in use by /someone_else" in err[-1], err
    assert not out.exists()


def test_a_free_domain_is_free_again_once_its_node_has_gone(ros_context):
    d = int(os.environ["ROS_DOMAIN_ID"])
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=d)
    node = rclpy.create_node("leaving_soon", context=ctx)
    node.destroy_node()
    ctx.try_shutdown()                      # a clean exit says goodbye: no lease to wait out
    domains.require_free([d], patience_s=10.0)


def test_runner_participants_discover_on_this_machine_unless_told(monkeypatch):
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    domains.init_client(int(os.environ["ROS_DOMAIN_ID"])).try_shutdown()
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")      # the user's choice stands
    domains.init_client(int(os.environ["ROS_DOMAIN_ID"])).try_shutdown()
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"


def test_every_participant_of_ours_starts_through_init_client_or_a_node_main():
    # a runner that calls rclpy.init itself takes the shell's discovery range (the whole subnet)
    allowed = {SRC / "prompter_common/prompter_common/ros/domains.py",
               SRC / "prompter_common/prompter_common/ros/node_support.py"}   # nodes: Graph sets their env
    raw = [str(p.relative_to(SRC)) for p in SRC.rglob("*.py") if "/build/" not in str(p)
           and p not in allowed and re.search(r"\brclpy\.init\(", p.read_text())]
    assert raw == []
