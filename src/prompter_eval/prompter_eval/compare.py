"""``prompter-benchmark-compare DIR [DIR ...]``: several benchmark runs in one table and chart.

This is how the paper's ablations are shown: one run per configuration (``--set search=random``,
``--set inflation_radius=0.10``, ...), then their ``summary.json`` files side by side.  Prints a
markdown table (SR, GC, PLWSR, PLWGC, episodes, failure modes, configuration) and writes a bar
chart of SR and PLWSR per run.  Runs over different episode sets are flagged: their numbers do
not compare.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import List

from prompter_sim_bridge import failure_modes
from prompter_sim_bridge.metrics import METRICS


class CompareError(ValueError):
    pass


def load(run_dir: str) -> dict:
    path = Path(run_dir) / "summary.json"
    try:
        summary = json.loads(path.read_text())
        summary["overall"]["SR"]          # a summary.json of another tool fails here, not later
    except FileNotFoundError:
        raise CompareError(f"{run_dir}: no summary.json (is it a prompter-benchmark --out directory?)") from None
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        raise CompareError(f"{path}: not a benchmark summary ({e})") from None
    summary["name"] = Path(os.path.abspath(run_dir)).name    # the directory as given (a link's own name)
    episodes = Path(run_dir) / "episodes.jsonl"
    if "failure_modes" not in summary and episodes.exists():   # a run from before they were counted
        records = [json.loads(t) for t in episodes.read_text().splitlines() if t.strip()]
        summary["failure_modes"] = dict(failure_modes.count(records))
    return summary


def describe(config: dict) -> str:
    """What sets a run apart: its switches and parameter file."""
    parts = [f"{k}={v}" for k, v in sorted(config.get("sets", {}).items())]
    if config.get("params"):
        parts.append(f"params {Path(config['params']).name}")
    if config.get("runner"):
        parts.append(f"by {config['runner']}")
    return ", ".join(parts) or "defaults"


def table(runs: List[dict]) -> List[str]:
    rows = ["| run | " + " | ".join(METRICS) + " | episodes | failure modes | configuration |",
            "|---|" + "---|" * len(METRICS) + "---|---|---|"]
    for r in runs:
        o = r["overall"]
        modes = ", ".join(f"{k} {v}" for k, v in sorted(r.get("failure_modes", {}).items(), key=lambda kv: -kv[1]))
        rows.append(f"| {r['name']} | " + " | ".join(f"{o[m]:.2f}" for m in METRICS) +
                    f" | {o['n']} | {modes or '-'} | {describe(r.get('config', {}))} |")
    return rows


def chart(runs: List[dict], path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    x = np.arange(len(runs))
    fig, ax = plt.subplots(figsize=(max(4.0, 1.3 * len(runs) + 1.5), 3.6))
    for k, (metric, colour) in enumerate((("SR", "#4c72b0"), ("PLWSR", "#dd8452"))):
        values = [r["overall"][metric] for r in runs]
        bars = ax.bar(x + (k - 0.5) * 0.38, values, 0.38, label=metric, color=colour)
        ax.bar_label(bars, fmt="%.1f", fontsize=8)
    ax.set_xticks(x, [r["name"] for r in runs], rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("%")
    ax.set_ylim(0, 118)                               # room above the bars for the legend
    ax.legend(loc="upper center", ncol=2, fontsize=8, frameon=False)
    ax.set_title(f"{runs[0]['config'].get('scenes', '')} {runs[0]['config'].get('split', '')}, "
                 f"{runs[0]['overall']['n']} episodes", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-benchmark-compare", description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", metavar="DIR", help="prompter-benchmark --out directories")
    ap.add_argument("--chart", default="compare.png", help="bar chart of SR and PLWSR per run (PNG)")
    ap.add_argument("--out", default=None, help="also write the table (markdown) here")
    a = ap.parse_args(argv)
    try:
        runs = [load(d) for d in a.runs]
    except CompareError as e:
        print(f"prompter-benchmark-compare: {e}", file=sys.stderr)
        return 2
    rows = table(runs)
    sets = {(r["config"].get("scenes"), r["config"].get("split"), r["overall"]["n"]) for r in runs}
    if len(sets) > 1:
        rows.append("")
        rows.append("Warning: these runs cover different episode sets; their numbers do not compare: "
                    + "; ".join(f"{r['name']}: {r['config'].get('scenes')} {r['config'].get('split')} "
                                f"{r['overall']['n']}" for r in runs))
    print("\n".join(rows))
    chart(runs, a.chart)
    print(f"chart: {a.chart}")
    if a.out:
        Path(a.out).write_text("\n".join(rows) + f"\n\n![SR and PLWSR per run]({Path(a.chart).name})\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
