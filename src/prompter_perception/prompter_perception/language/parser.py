"""The learned instruction parser: text -> the best parse tuple, its confidence, and the plan.

Each head gives a distribution over its field; a parse is scored as the sum of its fields'
log-probabilities, and only tuples seen in ALFRED's training annotations (with a small bonus) or
allowed by its task rules are candidates, so the parser never proposes an impossible combination
(a sliced mug, a movable receptacle in a simple pick-and-place).  The confidence is the best tuple's share of the candidates'
probability mass: near 1 for a clear English instruction, low for gibberish or an object the
vocabulary does not have.  Where the weights file holds a memory of the training goals, what
the nearest of them asked for is added to the score (``memory.py``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional, Tuple

import torch

from prompter_common.task_templates import Task, expand

from . import memory, model as M
from .data import FIELDS

DEFAULT_WEIGHTS = Path(__file__).resolve().parent.parent / "data" / "language" / "parser.safetensors"
MAX_CHARS = 4000           # far beyond MAX_TOKENS word pieces; bounds the tokenizer's work on huge inputs
LAMPS = ("DeskLamp", "FloorLamp")
# log-probability bonus of a tuple ALFRED's annotators asked for over one only the rules allow:
# measured with the shipped weights on valid_seen goal-only / on 300 procedural instructions over
# every allowed tuple: 0 -> 80.4% / 75.0%, 1 -> 81.3% / 70.3%, seen tuples only -> 81.6% / 37.7%
SEEN_BONUS = 1.0


class ParseError(ValueError):
    pass


@dataclass
class Parse:
    task: Task                      # with its subtasks expanded
    confidence: float
    field_confidence: Dict[str, float]


def join(goal: str, steps=()) -> str:
    """The one string the parser reads: the goal, then the step-by-step instructions."""
    return " ".join([goal.strip()] + [s.strip() for s in steps if s and s.strip()])


class LearnedParser:
    def __init__(self, weights=DEFAULT_WEIGHTS, threads: Optional[int] = None):
        if threads:
            torch.set_num_threads(threads)
        self.net, self.labels, self.info, self.memory = M.load(weights)
        self.tokenizer = M.tokenizer()

    @torch.no_grad()
    def scores(self, texts) -> Tuple[Dict[str, torch.Tensor], Optional[Dict[str, torch.Tensor]]]:
        """Log-probabilities per head for a batch of texts, and per field the log share of each
        value among the nearest training goals (None without a memory)."""
        enc = self.tokenizer([t[:MAX_CHARS] for t in texts], truncation=True, max_length=M.MAX_TOKENS,
                             padding=True, return_tensors="pt")
        pooled = self.net.pool(enc["input_ids"], enc["attention_mask"], enc.get("token_type_ids"))
        logp = {h: torch.log_softmax(v, dim=-1) for h, v in self.net.classify(pooled).items()}
        return logp, (self.memory.log_share(pooled) if self.memory is not None else None)

    def parse(self, text: str) -> Parse:
        return self.parse_batch([text])[0]

    def parse_batch(self, texts) -> list:
        for t in texts:
            if not isinstance(t, str):
                raise ParseError(f"an instruction must be text, got {type(t).__name__}")
            if not any(c.isalnum() for c in t):
                raise ParseError("the instruction is empty (no letters or digits)")
        logp, recalled = self.scores(texts)
        idx = self.labels.tuple_index                                    # (T, 5)
        joint = sum(logp[f][:, idx[:, k]] for k, f in enumerate(FIELDS))   # (B, T)
        joint[:, :len(self.labels.tuples)] += SEEN_BONUS
        if recalled is not None:
            joint += memory.WEIGHT * sum(recalled[f][:, idx[:, k]] for k, f in enumerate(FIELDS))
        share = torch.softmax(joint, dim=-1)
        out = []
        for b in range(len(texts)):
            best = int(joint[b].argmax())
            values = dict(zip(FIELDS, self.labels.candidates[best]))
            fields = {f: float(logp[f][b, self.labels.index[f][values[f]]].exp()) for f in FIELDS}
            toggle = ""
            if values["task_type"] == "look_at_obj_in_light":
                lamps = [c for c in LAMPS if c in self.labels.index["toggle_target"]]
                toggle = max(lamps, key=lambda c: float(logp["toggle_target"][b, self.labels.index["toggle_target"][c]]))
            task = Task(values["task_type"], values["object_target"], values["parent_target"],
                        values["mrecep_target"], toggle, values["sliced"] == "True")
            out.append(Parse(expand(task), float(share[b, best]), fields))
        return out


def main(argv=None) -> int:
    """``prompter-language-parse TEXT ...``: print each instruction's parse, confidence and plan."""
    import argparse
    import sys
    ap = argparse.ArgumentParser(prog="prompter-language-parse", description=main.__doc__.split(":")[1].strip())
    ap.add_argument("text", nargs="+", help="instructions (goal, optionally followed by step-by-step sentences)")
    ap.add_argument("--weights", default=str(DEFAULT_WEIGHTS))
    args = ap.parse_args(argv)
    try:
        parser = LearnedParser(args.weights)
    except M.ModelError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    status = 0
    for text in args.text:
        try:
            p = parser.parse(text)
        except ParseError as e:
            print(f"{text!r}: error: {e}")
            status = 1
            continue
        t = p.task
        print(f"{text!r}\n  {t.task_type}(object={t.object_target}, parent={t.parent_target or '-'}, "
              f"mrecep={t.mrecep_target or '-'}, sliced={t.sliced}, lamp={t.toggle_target or '-'}) "
              f"confidence {p.confidence:.2f}")
        print("  " + ", ".join(f"{a} {o}" for o, a in t.subtasks))
    return status
