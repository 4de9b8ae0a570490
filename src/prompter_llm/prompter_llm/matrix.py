"""prompter-collocation-matrix: the whole ALFRED collocation matrix from a language model.

Every class the search may look for x the 24 landmarks (the default statements prompt, or the
paper's averaged over its shuffles), with a progress bar; written to ``--out`` (JSON: the
scores, the probabilities and their provenance) and into the score cache.  ``--naive-sample N`` also
times N completions scored without prefix reuse (one full forward pass each) and prints the
extrapolated time of the whole matrix that way, as a ratio against the measured one.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from prompter_common import vocabulary as V

from . import prompt as PR
from .collocation import ENCODERS, NORMALISATIONS, PROMPTS, Collocation, Settings, normalise
from .scorer import ModelError


def alfred_targets():
    """Every class the semantic search may look for, in the vocabulary's order: pickupable
    objects, receptacles and landmarks (a Put's parent) and toggleable things (a lamp to look by);
    with all of them in the warm cache, no episode waits for the model."""
    wanted = set(V.PICKUPABLE) | set(V.LANDMARKS) | set(V.RECEPTACLES) | set(V.TOGGLEABLE)
    return [c for c in V.OBJECTS if c in wanted]


LISTS = {name: list(names) for name, names in V.COLLOCATION_LISTS.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-collocation-matrix", description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="", help="a .gguf file or a model directory (default: the embedded SmolLM2)")
    ap.add_argument("--device", default="cpu", choices=("cpu", "cuda"))
    ap.add_argument("--landmarks", default="alfred", choices=sorted(LISTS),
                    help="alfred: the 24 landmarks of the semantic search; receptacles: every receptacle "
                         "class, the list the controller asks when it orders containers to open")
    ap.add_argument("--prompt", default="statements", choices=PROMPTS,
                    help="statements (the default) or the paper's listing prompt")
    ap.add_argument("--pmi-weight", type=float, default=0.5, help="statements: share of the target-free score taken off")
    ap.add_argument("--encoder", default="minilm", choices=ENCODERS, help="statements: the sentence encoder as a member")
    ap.add_argument("--shuffles", type=int, default=20, help="paper prompt: landmark orders")
    ap.add_argument("--contexts", type=int, default=10, help="paper prompt: context sentences")
    ap.add_argument("--seed", type=int, default=0, help="paper prompt: seed of the shuffles")
    ap.add_argument("--normalisation", default="sum", choices=NORMALISATIONS,
                    help="paper prompt: for the probabilities written")
    ap.add_argument("--cache-dir", default=None, help="score cache (default $PROMPTER_LLM_CACHE or ~/.cache/prompter_llm)")
    ap.add_argument("--naive-sample", type=int, default=0, metavar="N",
                    help="also time N completions without prefix reuse and extrapolate")
    ap.add_argument("--out", required=True, help="JSON file to write")
    a = ap.parse_args(argv)
    try:
        settings = Settings(prompt=a.prompt, shuffles=a.shuffles, contexts=a.contexts, seed=a.seed,
                            normalisation=a.normalisation, pmi_weight=a.pmi_weight, encoder=a.encoder)
        coll = Collocation(a.model, a.device, settings, cache_dir=a.cache_dir)
        t0 = time.perf_counter()
        scorer = coll.scorer
        load_s = time.perf_counter() - t0
    except (ModelError, ValueError) as e:
        print(f"prompter-collocation-matrix: {e}", file=sys.stderr)
        return 2
    from tqdm import tqdm
    targets, landmarks = alfred_targets(), LISTS[a.landmarks]
    total = (len(targets) + 1) * len(landmarks) * (settings.shuffles if settings.prompt == "paper"
                                                   else len(PR.STATEMENTS) * len(PR.PREPOSITIONS))
    t1 = time.perf_counter()
    with tqdm(total=total, unit="completion", desc="collocation", file=sys.stderr) as bar:
        sums, counts, null, cached = coll.scores(targets, landmarks, progress=bar.update)
    seconds = time.perf_counter() - t1
    probs = normalise(sums, counts, null, settings)
    out = {"targets": targets, "landmarks": landmarks, "scores": sums.tolist(), "tokens": counts.tolist(),
           "null_scores": null.tolist(), "probabilities": probs.tolist(),
           "provenance": {"model": scorer.path, "model_sha256": coll.model_hash, "settings": settings.__dict__,
                          "cache_key": coll.key(landmarks), "from_cache": cached, "seconds": seconds,
                          "load_seconds": load_s, "command": "prompter-collocation-matrix " + " ".join(argv or sys.argv[1:])}}
    each = f"{settings.shuffles} shuffles" if settings.prompt == "paper" else f"{len(PR.STATEMENTS)} statements"
    print(f"{len(targets)} targets x {len(landmarks)} landmarks x {each}: "
          f"{seconds:.1f} s{' (from cache)' if cached else ''} (model load {load_s:.1f} s)")
    if a.naive_sample > 0 and settings.prompt == "paper":
        p = PR.build(landmarks, settings.contexts, np.random.default_rng([settings.seed, 0]))
        comps = [PR.completion(t, l) for t in targets for l in landmarks][:a.naive_sample]
        t2 = time.perf_counter()
        scorer.score_one_at_a_time(p.prefix, comps)
        per = (time.perf_counter() - t2) / len(comps)
        naive = per * total
        out["provenance"]["naive_seconds_extrapolated"] = naive
        print(f"without prefix reuse: {per * 1000:.1f} ms per completion on {len(comps)}, "
              f"{naive:.0f} s extrapolated to {total} ({naive / seconds:.1f}x slower)" if not cached else
              f"without prefix reuse: {per * 1000:.1f} ms per completion ({naive:.0f} s for {total})")
    # a cached query as the service answers it: one target against the landmark list
    fresh = Collocation(a.model, a.device, settings, cache_dir=a.cache_dir)
    times = []
    for t in targets[:100]:
        t3 = time.perf_counter()
        fresh.probabilities([t], landmarks)
        times.append(time.perf_counter() - t3)
    cached_ms = 1000 * float(np.median(times[1:]))      # the first read loads the cache file
    out["provenance"]["cached_query_ms"] = cached_ms
    print(f"cached query (1 target x {len(landmarks)} landmarks): {cached_ms:.2f} ms median of {len(times) - 1}")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
