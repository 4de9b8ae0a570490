"""prompter-collocation-analysis: how well the collocation matrix knows where things are (the
paper's table 5), plus two measures no softmax temperature changes.

Definitions.  Allowed = ALFRED's task generator's table (gen/constants.py's receptacle table,
``vocabulary.GENERATOR_RECEPTACLE_OBJECTS``) lets the object be placed on the landmark; the
placements only its expert demonstrations showed are not counted.  Targets = the pickupable
classes with at least one allowed landmark (60 for the 24 landmarks).

- PR, probability ratio: mean p over allowed (target, landmark) pairs / mean p over the others.
- RR, receptacle ratio: the top quarter of the landmarks by how many objects the table allows
  on each (round(0.25 * 24) = 6; a landmark tied with the last one taken is taken too, so
  the set never depends on the list's order), against the rest: mean p over pairs with a
  top landmark / mean p over pairs with another.  The set is printed.
- KL: for each object that ALFRED's episodes hide in a closed container at the start, the
  divergence KL(q || p) of p restricted to the closed-container landmarks and renormalised,
  from q, the share of the object's hidden placements in each container (episodes' initial
  object poses, assigned to containers by the scene rebuild); averaged over objects.  The
  same against the uniform distribution is printed beside it.
- AUC: within each target, the chance that an allowed landmark scores above a not-allowed one
  (ties count half), averaged over the targets with both kinds.  TOP1: the share of targets
  whose most likely landmark is allowed.  ARGMAX: how many targets have each landmark as
  their most likely one (a prior that likes a word whatever the object shows here).

Every figure is printed for all targets and for two fixed halves (vocabulary order, every
other target): a prompt or calibration is chosen on the ``tuning`` half, and the ``held-out``
half says whether the choice carries over.

p is the row of the matrix exactly as the semantic search uses it (softmax over the landmarks at
the prompt's temperature unless set); PR, RR and KL depend on it, AUC, TOP1 and ARGMAX do not.
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import Counter, defaultdict
from dataclasses import replace
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from prompter_common import vocabulary as V

from prompter_llm.collocation import ENCODERS, NORMALISATIONS, PROMPTS, Settings, normalise

PAPER = "the paper's GPT-Neo, 10 contexts: PR 1.91 RR 1.76 KL 1.05 (uniform KL 1.45)"


def closed_containers(landmarks: Sequence[str]) -> List[str]:
    return [l for l in landmarks if l in V.OPENABLE and l in V.RECEPTACLES]


def allowed(target: str, landmark: str) -> bool:
    """ALFRED's generator table: may the task generator place ``target`` on ``landmark``."""
    return V.can_place(target, landmark, generator=True)


def analysed_targets(targets: Sequence[str], landmarks: Sequence[str]) -> List[str]:
    """The pickupable targets with at least one allowed landmark, in the given order."""
    return [t for t in targets if t in V.PICKUPABLE and any(allowed(t, l) for l in landmarks)]


def halves(targets: Sequence[str]) -> Dict[str, List[str]]:
    """The fixed tuning and held-out halves: every other target in vocabulary order."""
    ordered = sorted(targets, key=V.OBJECTS.index)
    return {"tuning": ordered[0::2], "held-out": ordered[1::2]}


def top_landmarks(landmarks: Sequence[str], share: float = 0.25) -> List[str]:
    """The ``share`` of the landmarks that allow the most objects in the generator's table,
    with every landmark tied with the last one taken (so the list's order never decides)."""
    size = {l: len(V.GENERATOR_RECEPTACLE_OBJECTS.get(l, ())) for l in landmarks}
    n = max(1, int(round(share * len(landmarks))))
    cut = sorted(size.values(), reverse=True)[n - 1]
    return [l for l in landmarks if size[l] >= cut]


def hidden_placements(alfred_root: str, splits=("valid_seen", "train"), trials: int = 300) -> Dict[str, Counter]:
    """object class -> Counter of the closed container it starts in, over the first ``trials``
    distinct trajectories of ``splits`` (one annotation each: they share the scene)."""
    from prompter_sim_bridge.alfred.source import AlfredSource
    src = AlfredSource(alfred_root)
    seen, out = set(), defaultdict(Counter)
    containers = set(closed_containers(V.LANDMARKS))
    for split in splits:
        for eid in src.ids(split):
            trial = eid.rsplit(":", 1)[0]
            if trial in seen:
                continue
            if len(seen) >= trials:
                return out
            seen.add(trial)
            scene = src.load(eid)
            parents = {r.id: r.cls for r in scene.receptacles}
            for o in scene.objects:
                c = parents.get(o.parent)
                if c in containers:
                    out[o.cls][c] += 1
    return out


def kl(q: np.ndarray, p: np.ndarray) -> float:
    q, p = q / q.sum(), p / p.sum()
    nz = q > 0
    return float(np.sum(q[nz] * np.log(q[nz] / np.maximum(p[nz], 1e-12))))


def auc(scores: np.ndarray, allowed: np.ndarray) -> float:
    pos, neg = scores[allowed], scores[~allowed]
    diff = pos[:, None] - neg[None, :]
    return float(np.mean((diff > 0) + 0.5 * (diff == 0)))


def analyse(targets, landmarks, probs: np.ndarray, hidden: Optional[Dict[str, Counter]],
            subset: Optional[Sequence[str]] = None) -> dict:
    """The measures over the analysed targets (or over ``subset`` of them)."""
    probs = np.asarray(probs, float)
    names = analysed_targets(subset if subset is not None else targets, landmarks)
    rows = [list(targets).index(t) for t in names]
    ok = np.array([[allowed(t, l) for l in landmarks] for t in names])
    p = probs[rows]
    mixed = ok.any(axis=1) & ~ok.all(axis=1)
    top = np.array([l in top_landmarks(landmarks) for l in landmarks])
    best = np.argmax(p, axis=1)
    argmax = Counter(landmarks[j] for j in best)
    out = {"targets": len(rows), "PR": float(p[ok].mean() / p[~ok].mean()),
           "RR": float(p[:, top].mean() / p[:, ~top].mean()),
           "AUC": float(np.mean([auc(p[k], ok[k]) for k in np.flatnonzero(mixed)])),
           "TOP1": float(np.mean([ok[k, best[k]] for k in range(len(rows))])),
           "argmax": dict(argmax.most_common()), "argmax_max_share": max(argmax.values()) / len(rows),
           "top_landmarks": [l for l, t in zip(landmarks, top) if t],
           "mass_per_landmark": dict(zip(landmarks, (p.mean(axis=0)).round(4).tolist()))}
    if hidden:
        cont = closed_containers(landmarks)
        ci = [landmarks.index(c) for c in cont]
        kls, kus = [], []
        for obj, counts in sorted(hidden.items()):
            if obj not in names:
                continue
            q = np.array([counts.get(c, 0) for c in cont], float)
            pm = probs[list(targets).index(obj), ci]
            kls.append(kl(q, pm))
            kus.append(kl(q, np.ones(len(cont))))
        if kls:
            out.update({"KL": float(np.mean(kls)), "KL_uniform": float(np.mean(kus)), "KL_objects": len(kls),
                        "containers": cont})
    return out


def line(r: dict) -> str:
    kl_part = f" KL {r['KL']:.2f}" if "KL" in r else " KL n/a"
    uni = f" (uniform KL {r['KL_uniform']:.2f})" if "KL_uniform" in r else ""
    return (f"PR {r['PR']:.2f} RR {r['RR']:.2f}{kl_part} AUC {r['AUC']:.2f} TOP1 {r['TOP1']:.2f} "
            f"ARGMAX {100 * r['argmax_max_share']:.0f}%{uni}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-collocation-analysis", description=__doc__.split("\n\n")[0])
    ap.add_argument("--matrix", default=None, help="a prompter-collocation-matrix JSON "
                    "(default: the default model's matrix from the cache, computed if missing)")
    ap.add_argument("--model", default="")
    ap.add_argument("--prompt", default="statements", choices=PROMPTS, help="when computing: the prompt")
    ap.add_argument("--pmi-weight", type=float, default=0.5, help="statements: share of the target-free score taken off")
    ap.add_argument("--encoder", default="minilm", choices=ENCODERS, help="statements: the sentence encoder as a member")
    ap.add_argument("--contexts", type=int, default=10, help="paper prompt, when computing: context sentences")
    ap.add_argument("--shuffles", type=int, default=20, help="paper prompt, when computing: shuffles")
    ap.add_argument("--normalisation", default="sum", choices=NORMALISATIONS, help="paper prompt")
    ap.add_argument("--temperature", type=float, default=0.0,
                    help="the search's softmax temperature (default 0: the prompt's own)")
    ap.add_argument("--alfred-root", default="../shared/alfred", help="ALFRED data for the KL (default: ../shared/alfred)")
    ap.add_argument("--trials", type=int, default=300, help="ALFRED trajectories for the hidden-object distribution")
    ap.add_argument("--examples", type=int, default=8, help="print the top landmarks of this many targets")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    a = ap.parse_args(argv)
    settings = Settings(prompt=a.prompt, shuffles=a.shuffles, contexts=a.contexts, normalisation=a.normalisation,
                        temperature=a.temperature, pmi_weight=a.pmi_weight, encoder=a.encoder)
    if a.matrix:
        m = json.loads(Path(a.matrix).read_text())
        # the matrix says which prompt made its scores (files before the statements: the paper's)
        settings = replace(settings, prompt=m["provenance"]["settings"].get("prompt", "paper"))
        targets, landmarks = m["targets"], m["landmarks"]
        sums = np.array(m["scores"] if "scores" in m else m["log_likelihood"])      # older files: the latter
        counts, null = np.array(m["tokens"]), np.array(m.get("null_scores", m.get("null_log_likelihood")))
        source = f"{a.matrix} ({Path(m['provenance']['model']).name}, {m['provenance']['settings']})"
    else:
        from prompter_llm.collocation import Collocation
        from prompter_llm.matrix import alfred_targets
        from prompter_llm.scorer import ModelError
        try:
            coll = Collocation(a.model, settings=settings)
        except ModelError as e:
            print(f"prompter-collocation-analysis: {e}", file=sys.stderr)
            return 2
        targets, landmarks = alfred_targets(), list(V.LANDMARKS)
        sums, counts, null, cached = coll.scores(targets, landmarks)
        how = f"{a.contexts} contexts, {a.shuffles} shuffles" if a.prompt == "paper" else \
            f"statements, pmi weight {a.pmi_weight:g}, encoder {a.encoder}"
        source = f"{coll.name}, {how}{' (cache)' if cached else ''}"
    probs = normalise(sums, counts, null, settings)
    root = Path(a.alfred_root)
    hidden = hidden_placements(str(root), trials=a.trials) if (root / "json_2.1.0").is_dir() else None
    r = analyse(targets, list(landmarks), probs, hidden)
    what = f"the {settings.normalisation} log-likelihood" if settings.prompt == "paper" else "the statements' score"
    print(f"matrix: {source}; p = softmax over the landmarks of {what}, temperature {settings.softmax_temperature:g}")
    print(f"{r['targets']} targets, allowed by ALFRED's generator table; RR's top landmarks: "
          f"{', '.join(r['top_landmarks'])}; KL over "
          + (f"{r['KL_objects']} objects hidden in {', '.join(r['containers'])} ({a.trials} trajectories)"
             if "KL" in r else "nothing: no ALFRED data at " + str(root)))
    mass = sorted(r["mass_per_landmark"].items(), key=lambda kv: -kv[1])
    print("mean p per landmark (largest): " + ", ".join(f"{l} {v:.3f}" for l, v in mass[:5]))
    print("most likely landmark, targets each: " + ", ".join(f"{l} {n}" for l, n in r["argmax"].items()))
    for t in [t for t in ("Apple", "Mug", "Pillow", "SoapBar", "Knife", "CellPhone", "Egg", "Book") if t in targets][:a.examples]:
        row = probs[targets.index(t)]
        best = np.argsort(-row)[:3]
        print(f"  {t}: " + ", ".join(f"{landmarks[j]} {row[j]:.2f}{'' if allowed(t, landmarks[j]) else ' (not allowed)'}"
                                     for j in best))
    parts = {name: analyse(targets, list(landmarks), probs, hidden, subset=half)
             for name, half in halves(analysed_targets(targets, landmarks)).items()}
    print(PAPER)
    for name, part in parts.items():
        print(f"{name} half ({part['targets']} targets): {line(part)}")
    print(f"all {r['targets']} targets: {line(r)}")
    if a.json:
        Path(a.json).write_text(json.dumps(dict(r, halves=parts), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
