"""Why an episode failed, in the paper's categories (its failure-mode table), decided from what
the episode's record holds, never guessed.

- language error: the parse the controller followed differs from the episode's ground truth
  (task type, object, parent, movable receptacle, lamp, sliced), or the parser gave up;
- object in a closed receptacle: the search gave up on a class that was, at the end, only
  inside closed openable things (the sim says which);
- goal object not found: the search gave up on a class that was in view somewhere;
- interaction failure: the controller gave up on an action, or the episode hit the failure limit
  with more failed interactions than blocked moves;
- collision: the failure limit, reached mostly by blocked moves;
- other: anything else (all subtasks done yet the goal unmet, the step limit);
- run error: the graph failed (a node died, a timeout), not the agent;
- infeasible for this body: the robot's body cannot follow the expert at all (feasible.py), so
  the episode says nothing about the agent; counted apart, before every other category.
"""
from __future__ import annotations

import re
from collections import Counter
from typing import Dict, Iterable, Optional

INFEASIBLE = "infeasible for this body"
CATEGORIES = ("goal object not found", "interaction failure", "collision", "object in a closed receptacle",
              "language error", "other", "run error", INFEASIBLE)
PLAN_FIELDS = ("task_type", "object_target", "parent_target", "mrecep_target", "toggle_target", "sliced")
MAX_FAILURES = 10          # ALFRED's limit of failed actions per episode (the sim's default)
_SEARCHED = re.compile(r"searched everywhere for (\w+)")


def plan_matches(plan: Dict, truth: Dict) -> bool:
    """Whether a parse names the same task as the ground truth (subtasks follow from these)."""
    return all(plan.get(f) == truth.get(f) for f in PLAN_FIELDS)


def failure_mode(record: Dict, max_failures: int = MAX_FAILURES) -> Optional[str]:
    """The category of a failed episode's record; None for a success."""
    if record.get("success"):
        return None
    if record.get("error"):
        return "run error"
    if record.get("infeasible"):
        return INFEASIBLE
    reason = record.get("reason", "")
    if reason.startswith("language:") or record.get("plan_correct") is False:
        return "language error"
    searched = _SEARCHED.match(reason)
    if searched:
        hidden = searched.group(1) in record.get("enclosed_classes", ())
        return "object in a closed receptacle" if hidden else "goal object not found"
    if reason.startswith("gave up on"):
        return "interaction failure"
    failed = record.get("failed_actions", 0)
    if failed >= max_failures:
        return "collision" if 2 * record.get("collisions", 0) >= failed else "interaction failure"
    return "other"


def count(records: Iterable[Dict]) -> Counter:
    """Failed episodes per category (only the categories that occur)."""
    return Counter(m for m in (failure_mode(r) for r in records) if m is not None)
