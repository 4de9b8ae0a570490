"""prompter-graph-profile: where one graph's time goes, per node, over whole episodes.

Runs the episodes on one graph whose nodes profile themselves (prompter_common.ros.profiling),
then prints, per agent step: each node process's CPU (from /proc, the whole process), and in
it each callback's CPU, calls, wall time and how long its messages waited for the executor,
each topic's bytes and what (de)serialising them costs, and the parts code times itself (the
controller's wait for frame and map, its conversions, the policy).  ``--out DIR`` keeps the
nodes' JSON and the table (``profile.md``).

    prompter-graph-profile --scenes procedural --split houses --episodes 1 --set vision=learned
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path
from typing import Dict, List

from prompter_common.launch import NODES, SwitchError, node_parameters, parse_sets
from prompter_common.ros import profiling
from prompter_common.ros.domains import DomainBusy, allocate

from . import episode_args as EA
from .graph_runner import GraphRunner

TICK = os.sysconf("SC_CLK_TCK")


def process_cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` (its threads together)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def node_cpu(graph) -> Dict[str, float]:
    return {name: process_cpu_s(proc.pid) for name, proc in graph.procs.items()}


def rows_of(dump: dict, steps: int) -> List[dict]:
    """One node's profile rows, per agent step, the costliest first."""
    out = []
    for key, r in dump["rows"].items():
        waits, transits = r["waits_ms"], r.get("transit_ms", [])
        out.append({"key": key, "per_step": r["n"] / steps, "cpu_ms_step": 1e3 * r["cpu_s"] / steps,
                    "wall_ms_call": 1e3 * r["wall_s"] / max(r["n"], 1),
                    "transit_ms_median": statistics.median(transits) if transits else None,
                    "wait_ms_median": statistics.median(waits) if waits else None,
                    "kb_msg": r["bytes"] / r["sized"] / 1024 if r["sized"] else None,
                    "ser_ms": 1e3 * r["ser_s"] / r["sized"] if r["sized"] else None,
                    "deser_ms": 1e3 * r["deser_s"] / r["sized"] if r["sized"] else None})
    return sorted(out, key=lambda row: -row["cpu_ms_step"])


def _f(value, fmt="{:.2f}"):
    return "" if value is None else fmt.format(value)


def table(cpu: Dict[str, float], dumps: Dict[str, dict], steps: int, wall_s: float) -> str:
    total = sum(cpu.values())
    lines = [f"{steps} agent steps in {wall_s:.1f} s ({steps / wall_s:.2f} steps/s); "
             f"CPU of all nodes {1e3 * total / steps:.1f} ms per step", "",
             "| node | CPU ms per step | share |", "| --- | --- | --- |"]
    lines += [f"| {n} | {1e3 * c / steps:.1f} | {100 * c / total:.0f}% |"
              for n, c in sorted(cpu.items(), key=lambda kv: -kv[1])]
    lines += ["", "Within each node (a callback's CPU includes the publishes and sections it runs; "
              "`transit` is the median time from a message's write to its arrival in the process, "
              "`wait` from its arrival to its callback; sizes and (de)serialisation from every 10th "
              "message):", "",
              "| node | what | per step | CPU ms per step | wall ms per call | transit ms | wait ms | KB per msg | "
              "serialise ms | deserialise ms |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name in sorted(dumps, key=lambda n: -cpu.get(n, 0.0)):
        for r in rows_of(dumps[name], steps):
            if r["per_step"] < 0.005 and r["cpu_ms_step"] < 0.05:
                continue        # once-per-episode odds and ends
            lines.append(f"| {name} | `{r['key']}` | {r['per_step']:.2f} | {r['cpu_ms_step']:.2f} | "
                         f"{r['wall_ms_call']:.2f} | {_f(r['transit_ms_median'])} | {_f(r['wait_ms_median'])} | "
                         f"{_f(r['kb_msg'], '{:.1f}')} | "
                         f"{_f(r['ser_ms'], '{:.3f}')} | {_f(r['deser_ms'], '{:.3f}')} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-graph-profile", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    EA.add_episode_args(ap, count=1)
    EA.add_set_arg(ap)
    ap.add_argument("--params", default=None, help="ROS parameter file for the nodes")
    ap.add_argument("--out", default=None, help="keep the nodes' profiles and the table here")
    args = ap.parse_args(argv)
    try:
        sets = parse_sets(args.set)
        ids = EA.episode_ids(args)
    except (SwitchError, ValueError, OSError) as e:
        ap.error(str(e))
    out = Path(args.out or tempfile.mkdtemp(prefix="prompter-profile-"))
    out.mkdir(parents=True, exist_ok=True)
    os.environ[profiling.ENV] = str((out / "nodes").resolve())   # the graph's processes inherit it
    parameters = node_parameters(args.params, sets, {"sim_bridge": {"scenes": EA.scenes(args),
                                                                     "alfred_root": args.alfred_root}})
    try:
        [domain] = allocate(1, 100)
    except DomainBusy as e:
        print(f"prompter-graph-profile: {e}", file=sys.stderr)
        return 2
    runner = GraphRunner(0, domain, parameters, out, sets.get("instructions", "goal")).open()
    steps, wall = 0, 0.0
    try:
        runner.ready(ids[0])
        before = node_cpu(runner.graph)
        for eid in ids:
            record = runner.episode(eid)
            if record.get("error"):
                print(f"prompter-graph-profile: {eid}: {record['error']}", file=sys.stderr)
                return 1
            steps, wall = steps + record["steps"], wall + record["follow_s"]
            print(f"{eid}: {record['steps']} steps, {'success' if record['success'] else 'failure'}")
        cpu = {n: c - before[n] for n, c in node_cpu(runner.graph).items()}
    finally:
        runner.close()            # the nodes write their profiles as they stop
    dumps = {}
    for _pkg, name in NODES:
        path = out / "nodes" / f"{name}.json"
        if path.is_file():
            dumps[name] = json.loads(path.read_text())
    text = table(cpu, dumps, max(steps, 1), max(wall, 1e-9))
    (out / "profile.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
