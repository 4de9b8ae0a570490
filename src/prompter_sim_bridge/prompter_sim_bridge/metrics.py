"""ALFRED's metrics over a set of episodes: SR, GC, PLWSR, PLWGC, pooled as ALFRED pools them.

Per episode with expert length L* and agent length L (steps taken), ALFRED's evaluation weighs
success and the goal-condition rate by path efficiency min(1, L*/L), then pools:

- SR    = successes / episodes
- GC    = conditions met / conditions total, summed over all episodes (not a mean of rates)
- PLWSR = sum(s * min(1, L*/L) * L*) / sum(L*)
- PLWGC = sum(gc * min(1, L*/L) * L*) / sum(L*), gc = this episode's met / total

Records are the dicts the runners write (keys ``success``, ``conditions_met``,
``conditions_total``, ``steps``, ``expert_steps``; an ``error`` record counts as a failure with
no condition met).
"""
from __future__ import annotations

from collections import defaultdict
from typing import Dict, Iterable, List

EPS = 1e-9
METRICS = ("SR", "GC", "PLWSR", "PLWGC")


def summarize(records: Iterable[dict]) -> Dict[str, float]:
    """The four metrics in percent, plus the episode count ``n``, how many of them the robot's
    body cannot follow the expert through (``infeasible``; they count as failures) and the SR
    of the rest (``SR_feasible``)."""
    recs: List[dict] = list(records)
    n = len(recs)
    if n == 0:
        return {"n": 0, **{m: 0.0 for m in METRICS}, "infeasible": 0, "SR_feasible": 0.0}
    feasible = [r for r in recs if not r.get("infeasible")]
    sr_feasible = 100.0 * sum(1 for r in feasible if r.get("success")) / max(len(feasible), 1)
    succ = met = total = plw_s = plw_gc = weight = 0.0
    for r in recs:
        s = 1.0 if r.get("success") else 0.0
        m, t = float(r.get("conditions_met", 0)), float(r.get("conditions_total", 0))
        expert, steps = float(r.get("expert_steps", 0)), float(r.get("steps", 0))
        eff = min(1.0, expert / (steps + EPS))
        gc = m / t if t > 0 else s
        succ, met, total = succ + s, met + m, total + t
        plw_s += s * eff * expert
        plw_gc += gc * eff * expert
        weight += expert
    return {"n": n, "SR": 100.0 * succ / n, "GC": 100.0 * met / max(total, EPS),
            "PLWSR": 100.0 * plw_s / max(weight, EPS), "PLWGC": 100.0 * plw_gc / max(weight, EPS),
            "infeasible": n - len(feasible), "SR_feasible": sr_feasible}


def task_type(record: dict) -> str:
    """The ALFRED task type of a record: its own field, else read off the episode id."""
    if record.get("task_type"):
        return record["task_type"]
    eid = record.get("episode", "")
    if eid.startswith("procedural/"):
        parts = eid.split("/")
        return parts[2] if len(parts) > 3 else "other"
    return eid.split("-")[0] if "-" in eid else "other"


def by_task_type(records: Iterable[dict]) -> Dict[str, Dict[str, float]]:
    groups: Dict[str, List[dict]] = defaultdict(list)
    for r in records:
        groups[task_type(r)].append(r)
    return {k: summarize(v) for k, v in sorted(groups.items())}


def run_summary(records: List[dict], config: dict, steps_per_s: float, wall_s: float) -> dict:
    """A run's ``summary.json`` (what prompter-benchmark-compare reads), from either runner."""
    from .failure_modes import count
    return {"config": config, "overall": summarize(records), "by_task_type": by_task_type(records),
            "failure_modes": dict(count(records)), "steps_per_s": steps_per_s, "wall_s": wall_s}


def line(summary: Dict[str, float]) -> str:
    """``SR a.aa GC b.bb PLWSR c.cc PLWGC d.dd (N episodes)``, and where the body cannot follow
    the expert in some, ``(N episodes; K infeasible for this body, SR e.ee on the rest)``."""
    out = " ".join(f"{m} {summary[m]:.2f}" for m in METRICS) + f" ({summary['n']} episodes"
    k = summary.get("infeasible", 0)
    return out + (f"; {k} infeasible for this body, SR {summary['SR_feasible']:.2f} on the rest)" if k else ")")
