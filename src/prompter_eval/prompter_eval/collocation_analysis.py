"""prompter-collocation-analysis: how well the collocation matrix knows where things are (the
paper's table 5), plus two measures no softmax temperature changes.

Definitions (targets = the pickupable classes; allowed = ALFRED lets the object be put there):

- PR, probability ratio: mean p over allowed (target, landmark) pairs / mean p over the others.
- RR, receptacle ratio: the top 25% of the 24 landmarks by how many objects they allow (the
  receptacles where things are most often found) against the rest: mean p over pairs with a
  top landmark / mean p over pairs with another landmark.
- KL: for each object that ALFRED's episodes hide in a closed container at the start, the
  divergence KL(q || p) of p restricted to the closed-container landmarks and renormalised,
  from q, the share of the object's hidden placements in each container (episodes' initial
  object poses, assigned to containers by the scene rebuild); averaged over objects.  The
  same against the uniform distribution is printed beside it.
- AUC: within each target, the chance that an allowed landmark scores above a not-allowed one
  (ties count half), averaged over targets.  TOP1: the share of targets whose most likely
  landmark is allowed.

p is the row of the matrix exactly as the semantic search uses it (softmax over the landmarks at
the given temperature, 1 unless set); PR, RR and KL depend on it, AUC and TOP1 do not.
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import Counter, defaultdict
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from prompter_common import vocabulary as V

from prompter_llm.collocation import NORMALISATIONS, Settings, normalise

PAPER = "the paper's GPT-Neo, 10 contexts: PR 1.91 RR 1.76 KL 1.05 (uniform KL 1.45)"


def closed_containers(landmarks: Sequence[str]) -> List[str]:
    return [l for l in landmarks if l in V.OPENABLE and l in V.RECEPTACLES]


def top_landmarks(landmarks: Sequence[str], share: float = 0.25) -> List[str]:
    """The ``share`` of the landmarks that allow the most objects (ties by vocabulary order)."""
    n = max(1, int(round(share * len(landmarks))))
    return sorted(landmarks, key=lambda l: -len(V.RECEPTACLE_OBJECTS.get(l, ())))[:n]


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


def analyse(targets, landmarks, probs: np.ndarray, hidden: Optional[Dict[str, Counter]]) -> dict:
    probs = np.asarray(probs, float)
    rows = [i for i, t in enumerate(targets) if t in V.PICKUPABLE]
    allowed = np.array([[V.can_place(targets[i], l) for l in landmarks] for i in rows])
    p = probs[rows]
    mixed = allowed.any(axis=1) & ~allowed.all(axis=1)
    top = np.array([l in top_landmarks(landmarks) for l in landmarks])
    out = {"targets": len(rows), "PR": float(p[allowed].mean() / p[~allowed].mean()),
           "RR": float(p[:, top].mean() / p[:, ~top].mean()),
           "AUC": float(np.mean([auc(p[k], allowed[k]) for k in np.flatnonzero(mixed)])),
           "TOP1": float(np.mean([allowed[k, np.argmax(p[k])] for k in range(len(rows)) if allowed[k].any()])),
           "top_landmarks": [l for l, t in zip(landmarks, top) if t],
           "mass_per_landmark": dict(zip(landmarks, (p.mean(axis=0)).round(4).tolist()))}
    if hidden:
        cont = closed_containers(landmarks)
        ci = [landmarks.index(c) for c in cont]
        kls, kus = [], []
        for obj, counts in sorted(hidden.items()):
            if obj not in targets:
                continue
            q = np.array([counts.get(c, 0) for c in cont], float)
            pm = probs[targets.index(obj), ci]
            kls.append(kl(q, pm))
            kus.append(kl(q, np.ones(len(cont))))
        out.update({"KL": float(np.mean(kls)), "KL_uniform": float(np.mean(kus)), "KL_objects": len(kls),
                    "containers": cont})
    return out


def line(r: dict) -> str:
    kl_part = f" KL {r['KL']:.2f}" if "KL" in r else " KL n/a"
    uni = f" (uniform KL {r['KL_uniform']:.2f})" if "KL_uniform" in r else ""
    return f"PR {r['PR']:.2f} RR {r['RR']:.2f}{kl_part} AUC {r['AUC']:.2f} TOP1 {r['TOP1']:.2f}{uni}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="prompter-collocation-analysis", description=__doc__.split("\n\n")[0])
    ap.add_argument("--matrix", default=None, help="a prompter-collocation-matrix JSON "
                    "(default: the default model's matrix from the cache, computed if missing)")
    ap.add_argument("--model", default="")
    ap.add_argument("--contexts", type=int, default=10, help="when computing: context sentences")
    ap.add_argument("--shuffles", type=int, default=20, help="when computing: shuffles")
    ap.add_argument("--normalisation", default="sum", choices=NORMALISATIONS)
    ap.add_argument("--temperature", type=float, default=1.0, help="the search's softmax temperature")
    ap.add_argument("--alfred-root", default="../shared/alfred", help="ALFRED data for the KL (default: ../shared/alfred)")
    ap.add_argument("--trials", type=int, default=300, help="ALFRED trajectories for the hidden-object distribution")
    ap.add_argument("--examples", type=int, default=8, help="print the top landmarks of this many targets")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    a = ap.parse_args(argv)
    settings = Settings(shuffles=a.shuffles, contexts=a.contexts, normalisation=a.normalisation,
                        temperature=a.temperature)
    if a.matrix:
        m = json.loads(Path(a.matrix).read_text())
        targets, landmarks = m["targets"], m["landmarks"]
        sums, counts, null = np.array(m["log_likelihood"]), np.array(m["tokens"]), np.array(m["null_log_likelihood"])
        source = f"{a.matrix} ({Path(m['provenance']['model']).name}, {m['provenance']['settings']})"
    else:
        from .collocation import Collocation
        from .matrix import alfred_targets
        from .scorer import ModelError
        try:
            coll = Collocation(a.model, settings=settings)
        except ModelError as e:
            print(f"prompter-collocation-analysis: {e}", file=sys.stderr)
            return 2
        targets, landmarks = alfred_targets(), list(V.LANDMARKS)
        sums, counts, null, cached = coll.scores(targets, landmarks)
        source = f"{coll.name}, {a.contexts} contexts, {a.shuffles} shuffles{' (cache)' if cached else ''}"
    probs = normalise(sums, counts, null, settings)
    root = Path(a.alfred_root)
    hidden = hidden_placements(str(root), trials=a.trials) if (root / "json_2.1.0").is_dir() else None
    r = analyse(targets, list(landmarks), probs, hidden)
    print(f"matrix: {source}; p = softmax over the landmarks of the {a.normalisation} log-likelihood, "
          f"temperature {a.temperature:g}")
    print(f"RR's top 25% landmarks: {', '.join(r['top_landmarks'])}; KL over "
          + (f"{r['KL_objects']} objects hidden in {', '.join(r['containers'])} ({a.trials} trajectories)"
             if hidden else "nothing: no ALFRED data at " + str(root)))
    mass = sorted(r["mass_per_landmark"].items(), key=lambda kv: -kv[1])
    print("mean p per landmark (largest): " + ", ".join(f"{l} {v:.3f}" for l, v in mass[:5]))
    for t in [t for t in ("Apple", "Mug", "Pillow", "SoapBar", "Knife", "CellPhone", "Egg", "Book") if t in targets][:a.examples]:
        row = probs[targets.index(t)]
        best = np.argsort(-row)[:3]
        print(f"  {t}: " + ", ".join(f"{landmarks[j]} {row[j]:.2f}{'' if V.can_place(t, landmarks[j]) else ' (not allowed)'}"
                                     for j in best))
    print(PAPER)
    print(line(r))
    if a.json:
        Path(a.json).write_text(json.dumps(r, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
