"""p(target | landmark) read off a language model by prompting (the paper's collocation).

For each shuffle (a random order of the landmarks and of the context sentences, seeded) every
(target, landmark) completion is scored by its log-likelihood given the shared prefix
(:mod:`.scorer`); the scores are averaged over the shuffles, because one order alone moves the
ratios by +-0.3 (the position of a landmark in the list biases the model towards it).

From scores to a distribution: for one target t, log p(" t prep l." | prefix) = log p(t | prefix)
+ log p(" prep l." | prefix, t).  The first term is the same for every landmark, so a softmax
over the landmarks of the score (divided by a temperature, 1 by default) is the model's own
conditional distribution of where t is, restricted to the listed landmarks.  That row is the
weight of each landmark's map layer in the semantic search, which the paper calls
p(target | landmark).  Two other normalisations are kept for the analysis: ``mean`` (the score
per token, so long names are not penalised) and ``pmi`` (minus the score of " something prep
l.", which removes the model's prior for a landmark whatever the target).

Scores are cached on disk, keyed by everything that changes them (the model file's hash, the
template, the contexts, the names and prepositions, the landmarks, shuffles, contexts and seed);
a package-shipped warm cache holds the full ALFRED matrix of the default model.
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Dict, Optional, Sequence, Tuple

import numpy as np

from prompter_common.vocabulary import preposition

from . import prompt as PR
from .scorer import default_cache_dir

NULL = "something"             # the target-free completion of the pmi normalisation
NORMALISATIONS = ("sum", "mean", "pmi")
WARM_DIR = Path(__file__).parent / "data" / "cache"


@dataclass(frozen=True)
class Settings:
    shuffles: int = 20
    contexts: int = 10
    seed: int = 0
    normalisation: str = "sum"
    temperature: float = 1.0

    def __post_init__(self):
        if self.shuffles < 1:
            raise ValueError("shuffles must be at least 1")
        if not 0 <= self.contexts <= len(PR.CONTEXTS):
            raise ValueError(f"contexts must be 0 to {len(PR.CONTEXTS)}, got {self.contexts}")
        if self.normalisation not in NORMALISATIONS:
            raise ValueError(f"normalisation must be one of {', '.join(NORMALISATIONS)}")
        if self.temperature <= 0:
            raise ValueError("temperature must be positive")


def normalise(sums: np.ndarray, counts: np.ndarray, null_sums: Optional[np.ndarray], settings: Settings) -> np.ndarray:
    """Rows of p over the landmarks from mean summed log-likelihoods (T, L)."""
    s = np.asarray(sums, float)
    if settings.normalisation == "mean":
        s = s / np.maximum(np.asarray(counts, float), 1)
    elif settings.normalisation == "pmi":
        s = s - np.asarray(null_sums, float)[None, :]
    z = s / settings.temperature
    z = z - z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


class Collocation:
    """The model's collocation matrix, cached: ``probabilities(targets, landmarks)``."""

    def __init__(self, model: str = "", device: str = "cpu", settings: Settings = Settings(),
                 cache_dir: Optional[Path] = None, scorer=None):
        """``model``: a .gguf file or model directory ('' = the embedded default).  The model is
        loaded only when a score is missing from the cache (or ``scorer`` is given, loaded)."""
        from .scorer import fingerprint, resolve
        directory, gguf = resolve(scorer.path if scorer is not None else model)
        self.path = str(Path(directory) / gguf) if gguf else directory
        self.name = Path(self.path).stem
        self.device, self.settings, self._scorer = device, settings, scorer
        self.cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
        self.model_hash = fingerprint(self.path)
        self._tables: Dict[str, dict] = {}

    @property
    def scorer(self):
        if self._scorer is None:
            from .scorer import Scorer
            self._scorer = Scorer(self.path, self.device)
        return self._scorer

    # -- cache -------------------------------------------------------------------------------------
    def key(self, landmarks: Sequence[str]) -> str:
        """Everything that changes a score of this landmark list, hashed (temperature and
        normalisation do not: they are applied to the cached scores)."""
        s = self.settings
        spec = {"model": self.model_hash, "query": PR.QUERY, "completion": PR.COMPLETION,
                "contexts": PR.CONTEXTS, "landmarks": [(l, PR.phrase(l), preposition(l)) for l in landmarks],
                "shuffles": s.shuffles, "n_contexts": s.contexts, "seed": s.seed}
        return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:32]

    def _table(self, landmarks) -> dict:
        key = self.key(landmarks)
        if key not in self._tables:
            table = {"landmarks": list(landmarks), "rows": {}}
            for d in (WARM_DIR, self.cache_dir):   # shipped warm cache first, the user's on top
                f = d / f"{key}.json"
                if f.is_file():
                    try:
                        table["rows"].update(json.loads(f.read_text())["rows"])
                    except (ValueError, KeyError):
                        pass                       # a damaged cache file is recomputed, not fatal
            self._tables[key] = table
        return self._tables[key]

    def _save(self, landmarks, provenance: dict):
        key = self.key(landmarks)
        table = dict(self._tables[key], provenance=provenance)
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.cache_dir, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            json.dump(table, fh)
        os.chmod(tmp, 0o644)
        os.replace(tmp, self.cache_dir / f"{key}.json")   # atomic: an interrupted write loses nothing

    # -- scores ------------------------------------------------------------------------------------
    def scores(self, targets: Sequence[str], landmarks: Sequence[str],
               progress: Optional[Callable[[int], None]] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """(mean summed log-likelihood (T, L), completion token counts (T, L), the target-free
        row (L,), whether all came from the cache).  ``progress(n)``: n more completions scored."""
        landmarks = list(landmarks)
        rows = self._table(landmarks)["rows"]
        wanted = list(dict.fromkeys(list(targets) + [NULL]))
        missing = [t for t in wanted if t not in rows]
        if missing:
            t0 = time.perf_counter()
            sums = np.zeros((len(missing), len(landmarks)))
            comps = [PR.completion(t, l) for t in missing for l in landmarks]
            counts = np.array([len(self.scorer.tokens(c)) for c in comps]).reshape(sums.shape)
            for k in range(self.settings.shuffles):
                p = PR.build(landmarks, self.settings.contexts, np.random.default_rng([self.settings.seed, k]))
                sums += self.scorer.score(p.prefix, comps).reshape(sums.shape)
                if progress:
                    progress(len(comps))
            sums /= self.settings.shuffles
            for t, srow, crow in zip(missing, sums, counts):
                rows[t] = {"sum": srow.tolist(), "tokens": crow.tolist()}
            self._save(landmarks, {"model": Path(self.path).name, "command": " ".join(sys.argv), "model_sha256": self.model_hash,
                                   "settings": asdict(self.settings), "seconds": time.perf_counter() - t0,
                                   "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
        sums = np.array([rows[t]["sum"] for t in targets]).reshape(len(targets), len(landmarks))
        counts = np.array([rows[t]["tokens"] for t in targets]).reshape(len(targets), len(landmarks))
        return sums, counts, np.array(rows[NULL]["sum"]), not missing

    def probabilities(self, targets: Sequence[str], landmarks: Sequence[str]) -> Tuple[np.ndarray, bool]:
        """(T, L) rows of p over the landmarks for each target, and whether it came from the cache."""
        sums, counts, null, cached = self.scores(targets, landmarks)
        return normalise(sums, counts, null, self.settings), cached
