"""``prompter-language-eval``: exact-match accuracy of the parser on an ALFRED split.

Prints the accuracy per field, the commonest confusions, the parse latency (one instruction at a
time, as the node parses), and last ``exact-match: x.x% (N annotations)`` over FILM's five-field
tuple (task type, object, parent, movable receptacle, sliced).
"""
from __future__ import annotations

import argparse
import collections
import statistics
import sys
import time

from .data import FIELDS, DataError, load_split
from .model import ModelError
from .parser import DEFAULT_WEIGHTS, LearnedParser, join


def evaluate(parser: LearnedParser, examples, steps: bool, batch_size: int = 64) -> dict:
    texts = [join(e.goal, e.steps) if steps else e.goal for e in examples]
    parses = []
    for i in range(0, len(texts), batch_size):
        parses += parser.parse_batch(texts[i:i + batch_size])
    per_field = collections.Counter()
    confusions = collections.Counter()
    exact = 0
    for e, p in zip(examples, parses):
        got = (p.task.task_type, p.task.object_target, p.task.parent_target, p.task.mrecep_target, str(p.task.sliced))
        want = e.parse()
        for f, g, w in zip(FIELDS, got, want):
            per_field[f] += g == w
            if g != w:
                confusions[(f, w or "-", g or "-")] += 1
        exact += got == want
    n = len(examples)
    return {"n": n, "exact": 100.0 * exact / n, "fields": {f: 100.0 * per_field[f] / n for f in FIELDS},
            "confusions": confusions.most_common(8)}


def latency_ms(parser: LearnedParser, texts, repeats: int = 50) -> float:
    times = []
    for k in range(repeats):
        t = time.perf_counter()
        parser.parse(texts[k % len(texts)])
        times.append(1000.0 * (time.perf_counter() - t))
    return statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0].strip("`: "))
    ap.add_argument("--alfred-root", required=True)
    ap.add_argument("--split", default="valid_seen")
    ap.add_argument("--steps", action="store_true", help="read the step-by-step instructions after the goal")
    ap.add_argument("--weights", default=str(DEFAULT_WEIGHTS))
    ap.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's)")
    args = ap.parse_args(argv)
    try:
        examples = load_split(args.alfred_root, args.split)
        parser = LearnedParser(args.weights, threads=args.threads)
    except (DataError, ModelError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    r = evaluate(parser, examples, args.steps)
    form = "goal + step-by-step" if args.steps else "goal only"
    print(f"split {args.split}, {form}, weights {args.weights}")
    for f, acc in r["fields"].items():
        print(f"  {f:<14} {acc:5.1f}%")
    print("  commonest errors (field: truth -> parse, count):")
    for (f, w, g), c in r["confusions"]:
        print(f"    {f}: {w} -> {g}  {c}")
    texts = [join(e.goal, e.steps) if args.steps else e.goal for e in examples[:50]]
    print(f"parse latency: median {latency_ms(parser, texts):.1f} ms (one instruction, after load)")
    print(f"exact-match: {r['exact']:.1f}% ({r['n']} annotations)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
