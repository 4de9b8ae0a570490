"""``prompter-fault-drill``: a benchmark run that loses nodes, and proof that it loses no episode.

Runs ``prompter-benchmark`` on procedural room episodes with two graphs and SIGKILLs a random
node of a random graph every 20-40 s (seeded). Then checks the run's ``episodes.jsonl``: every
episode exactly once, and every run error naming a node the drill killed in that worker's
graph. Then ``--resume --retry-errors`` (no kills) must complete them all. Prints
``drill: N kills, M episodes, all accounted for`` and exits 0, or names what is missing and
exits 1. ``scripts/fault_drill.sh`` runs it with the issue's numbers (about 10 minutes here).
"""
from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import List, Optional, Tuple

from prompter_common.launch import NODES

NODE_NAMES = tuple(exe for _pkg, exe in NODES)


def graph_nodes(parent: int) -> List[Tuple[int, str, str]]:
    """(pid, node, ROS domain) of each live node process the runner ``parent`` started, read
    from /proc (a node's command line names its executable, its environment its domain)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat[stat.rindex(")") + 2:].split()[1])
            if ppid != parent or stat[stat.rindex(")") + 2] == "Z":
                continue
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            env = dict(kv.split(b"=", 1) for kv in (entry / "environ").read_bytes().split(b"\0") if b"=" in kv)
        except (OSError, ValueError, IndexError):
            continue                          # gone while we looked
        name = next((n for n in NODE_NAMES for a in argv[:3] if a.decode(errors="replace").endswith(n)), None)
        if name:
            found.append((int(entry.name), name, env.get(b"ROS_DOMAIN_ID", b"?").decode()))
    return found


def check(records: List[dict], ids: List[str], kills: List[dict]) -> List[str]:
    """What the drill finds wrong with a run's records (empty: all accounted for): an episode
    missing or twice, or a run error that names no node killed in its graph's ROS domain."""
    problems = []
    counts = Counter(r["episode"] for r in records)
    problems += [f"{e} is missing" for e in ids if e not in counts]
    problems += [f"{e} is recorded {n} times" for e, n in counts.items() if n > 1]
    problems += [f"{e} is not an episode of the run" for e in counts if e not in ids]
    for r in records:
        if r.get("error"):
            killed = {k["node"] for k in kills if k["domain"] == str(r.get("domain"))}
            if not any(f"{n} exited" in r["error"] for n in killed):
                problems.append(f"{r['episode']}: run error names no node killed in its graph: {r['error'][:160]}")
    return problems


def read_records(path: Path) -> List[dict]:
    return [json.loads(t) for t in path.read_text().splitlines() if t.strip()]


def benchmark_cmd(args, out: Path, *more: str) -> List[str]:
    return [sys.executable, "-m", "prompter_eval.benchmark", "--scenes", "procedural", "--split", "rooms",
            "--episodes", str(args.episodes), "--workers", str(args.workers), "--out", str(out),
            "--timeout", str(args.timeout), *(["--domain-base", str(args.domain_base)] if args.domain_base is not None
                                              else []), *more]


def drill(args, folder: Path) -> int:
    """The drill in ``folder``: the run in ``run/``, the benchmark's stderr in ``benchmark.log``."""
    rng = random.Random(args.seed)
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "run"
    log = open(folder / "benchmark.log", "w")
    proc = subprocess.Popen(benchmark_cmd(args, out), stdout=subprocess.DEVNULL, stderr=log)
    kills: List[dict] = []
    t0 = time.monotonic()
    next_kill = t0 + rng.uniform(*args.every)
    while proc.poll() is None:
        time.sleep(0.5)
        nodes = graph_nodes(proc.pid)
        if time.monotonic() < next_kill or not nodes:
            continue
        domain = rng.choice(sorted({d for _p, _n, d in nodes}))
        pid, name, _d = rng.choice(sorted(n for n in nodes if n[2] == domain))
        try:
            os.kill(pid, 9)
        except ProcessLookupError:
            continue
        kills.append({"t": round(time.monotonic() - t0, 1), "node": name, "domain": domain})
        print(f"drill: {kills[-1]['t']:7.1f} s: killed {name} of the graph in ROS domain {domain}", flush=True)
        next_kill = time.monotonic() + rng.uniform(*args.every)
    log.close()
    if proc.returncode != 0:
        print(f"drill: the benchmark exited with {proc.returncode}; see {log.name}")
        return 1
    ids = json.loads((out / "run.json").read_text())["episodes"]
    records = read_records(out / "episodes.jsonl")
    problems = check(records, ids, kills)
    errors = [r for r in records if r.get("error")]
    restarts = Path(log.name).read_text()
    print(f"drill: {len(kills)} kills; {len(errors)} ended an episode as a run error, "
          f"{restarts.count('starting its graph again')} hit a graph while it started, "
          f"{restarts.count('graph restarted before')} one between episodes")
    if problems:
        print("drill: " + "\ndrill: ".join(problems))
        return 1
    t1 = time.monotonic()
    again = subprocess.run(benchmark_cmd(args, out, "--resume", "--retry-errors"), stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True)
    records = read_records(out / "episodes.jsonl")
    left = [r["episode"] for r in records if r.get("error")]
    problems = check(records, ids, []) + [f"{e} still ends in a run error" for e in left]
    if again.returncode != 0 or problems:
        print(f"drill: --resume --retry-errors exited with {again.returncode}: {again.stderr.strip()[-300:]}")
        print("drill: " + "\ndrill: ".join(problems))
        return 1
    print(f"drill: --resume --retry-errors ran the {len(errors)} again in {time.monotonic() - t1:.0f} s; "
          f"SR {100.0 * sum(r['success'] for r in records) / len(records):.2f} over the {len(records)}")
    print(f"drill: {len(kills)} kills, {len(ids)} episodes, all accounted for")
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-fault-drill", description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20, help="procedural room episodes (default 20)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--every", type=float, nargs=2, default=(20.0, 40.0), metavar=("MIN", "MAX"),
                    help="seconds between kills, drawn uniformly (default 20 40)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds one episode may take at most")
    ap.add_argument("--domain-base", type=int, default=None, help="as prompter-benchmark's")
    ap.add_argument("--out", default=None, help="the drill's folder, new or empty (default: a temporary one, kept)")
    args = ap.parse_args(argv)
    if args.every[0] <= 0 or args.every[1] < args.every[0]:
        ap.error("--every needs 0 < MIN <= MAX")
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="prompter-drill-"))
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        ap.error(f"--out {out} is not a new or empty folder: the drill starts a run of its own")
    print(f"drill: {args.episodes} episodes, {args.workers} workers, a node killed every "
          f"{args.every[0]:.0f}-{args.every[1]:.0f} s; its files go to {out}", flush=True)
    return drill(args, out)


if __name__ == "__main__":
    sys.exit(main())
