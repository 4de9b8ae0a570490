"""p(target | landmark) read off pretrained models by prompting (the paper's collocation).

Two prompts (``Settings.prompt``):

- ``statements`` (the default): eleven sentences that end where a place would follow ("When I
  walked into the room, I saw an apple ..."), each scored with " in the fridge." and " on the
  fridge." (:mod:`.prompt`).  Per sentence, the score of a (target, landmark) is its
  log-likelihood minus ``pmi_weight`` times that of the target-free "something" (how much the
  model likes the landmark's words whatever the object: SmolLM2 put desks and drawers first for
  46 of 60 objects), standardised over the landmarks; the sentences' scores are averaged, with
  the sentence encoder's similarity (:mod:`.encoder`) as one more member, and the average is
  standardised again.  p is a softmax of that over the landmarks at ``temperature``, 0.75 unless
  set: the rows are then as peaked as the paper prompt's were at 1 (mean entropy 2.5 nats over
  the 60 objects, against 3.2 for equal weights), so the search changes where its mass goes,
  not how sharply.
- ``paper``: the paper's one sentence after a list of all landmarks, "If I can search from a
  fridge, ..., I might find an apple in a fridge.", averaged over shuffles of the list (one
  order alone moves the ratios by +-0.3: the position of a landmark biases the model towards
  it).  A softmax of the log-likelihood is the model's own conditional distribution of where
  the target is among the listed landmarks (log p(" t prep l." | prefix) = log p(t | prefix) +
  log p(" prep l." | prefix, t), the first term the same for every landmark); ``mean`` (per
  token) and ``pmi`` (minus the target-free score) are the variants measured.

The row of a target is the weight of each landmark's map layer in the semantic search, which
the paper calls p(target | landmark).  Scores are cached on disk, keyed by everything that
changes them (the models' hashes, the sentences, the names and prepositions, the landmarks;
for ``paper`` also the shuffles, contexts and seed); the weights and the temperature are applied
to the cached scores.  A package-shipped warm cache holds the full ALFRED matrix of the default.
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

from prompter_common.vocabulary import natural_name, preposition
from prompter_common.wheels import WheelFileError

from . import encoder as ENC
from . import prompt as PR
from .scorer import ModelError, default_cache_dir

NULL = "something"             # the target-free completion of the pmi normalisation
NORMALISATIONS = ("sum", "mean", "pmi")
PROMPTS = ("statements", "paper")
PROMPT_TEMPERATURE = {"statements": 0.75, "paper": 1.0}
ENCODERS = ("minilm", "off")
WARM_DIR = Path(__file__).parent / "data" / "cache"


@dataclass(frozen=True)
class Settings:
    prompt: str = "statements"
    shuffles: int = 20            # paper: landmark orders averaged over
    contexts: int = 10            # paper: context sentences
    seed: int = 0                 # paper: of the shuffles
    normalisation: str = "sum"    # paper: sum, mean or pmi
    temperature: float = 0.0      # 0: the prompt's own (statements 0.75, paper 1)
    pmi_weight: float = 0.5       # statements: share of the target-free score taken off
    encoder: str = "minilm"       # statements: the sentence encoder as one more member, or off

    def __post_init__(self):
        if self.prompt not in PROMPTS:
            raise ValueError(f"prompt must be one of {', '.join(PROMPTS)}, got {self.prompt!r}")
        if self.encoder not in ENCODERS:
            raise ValueError(f"encoder must be one of {', '.join(ENCODERS)}, got {self.encoder!r}")
        if not 0.0 <= self.pmi_weight <= 1.0:
            raise ValueError("pmi_weight must be from 0 to 1")
        if self.shuffles < 1:
            raise ValueError("shuffles must be at least 1")
        if not 0 <= self.contexts <= len(PR.CONTEXTS):
            raise ValueError(f"contexts must be 0 to {len(PR.CONTEXTS)}, got {self.contexts}")
        if self.normalisation not in NORMALISATIONS:
            raise ValueError(f"normalisation must be one of {', '.join(NORMALISATIONS)}")
        if self.temperature < 0:
            raise ValueError("temperature must be positive (0: the prompt's own)")

    @property
    def softmax_temperature(self) -> float:
        return self.temperature or PROMPT_TEMPERATURE[self.prompt]


def standardised(s: np.ndarray) -> np.ndarray:
    """Each row to mean 0, standard deviation 1 (a constant row to 0)."""
    s = np.asarray(s, float)
    sd = s.std(axis=1, keepdims=True)
    return (s - s.mean(axis=1, keepdims=True)) / np.where(sd > 0, sd, 1.0)


def normalise(sums: np.ndarray, counts: np.ndarray, null_sums: Optional[np.ndarray], settings: Settings) -> np.ndarray:
    """Rows of p over the landmarks: a softmax of the scores (T, L) at the temperature; for the
    paper's prompt the scores are mean summed log-likelihoods, taken per token (``mean``) or
    minus the target-free row (``pmi``) first; the statements' scores come combined."""
    s = np.asarray(sums, float)
    if settings.prompt == "paper" and settings.normalisation == "mean":
        s = s / np.maximum(np.asarray(counts, float), 1)
    elif settings.prompt == "paper" and settings.normalisation == "pmi":
        s = s - np.asarray(null_sums, float)[None, :]
    z = s / settings.softmax_temperature
    z = z - z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def combine(statements: np.ndarray, null: np.ndarray, encoder: Optional[np.ndarray], pmi_weight: float) -> np.ndarray:
    """The statements prompt's score (T, L): ``statements`` (T, K, L) log-likelihoods per
    sentence, ``null`` (K, L) the target-free ones, ``encoder`` (T, L) similarities or None."""
    members = [standardised(statements[:, k] - pmi_weight * null[k][None, :]) for k in range(statements.shape[1])]
    if encoder is not None:
        members.append(standardised(encoder))
    return standardised(np.mean(members, axis=0))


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
        try:
            self.encoder_hash = ENC.fingerprint() if settings.prompt == "statements" and settings.encoder == "minilm" \
                else "off"
        except WheelFileError as e:
            raise ModelError(f"{e}; or set encoder off") from None
        self._encoder = None
        self._tables: Dict[str, dict] = {}

    @property
    def scorer(self):
        if self._scorer is None:
            from .scorer import Scorer
            self._scorer = Scorer(self.path, self.device)
        return self._scorer

    # -- cache -------------------------------------------------------------------------------------
    def key(self, landmarks: Sequence[str]) -> str:
        """Everything that changes a score of this landmark list, hashed (the temperature, the
        normalisation and the pmi weight do not: they are applied to the cached scores)."""
        s = self.settings
        if s.prompt == "paper":
            spec = {"model": self.model_hash, "query": PR.QUERY, "completion": PR.COMPLETION,
                    "contexts": PR.CONTEXTS, "landmarks": [(l, PR.phrase(l), preposition(l)) for l in landmarks],
                    "shuffles": s.shuffles, "n_contexts": s.contexts, "seed": s.seed}
        else:
            spec = {"model": self.model_hash, "prompt": "statements", "statements": PR.STATEMENTS,
                    "prepositions": PR.PREPOSITIONS, "encoder": self.encoder_hash, "place": ENC.PLACE,
                    "landmarks": [(l, PR.phrase(l), natural_name(l), preposition(l)) for l in landmarks]}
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
        """(scores (T, L), completion token counts (T, L), the target-free row (L,), whether all
        came from the cache).  The scores: for the paper's prompt the mean summed log-likelihood,
        for the statements their combined score (:func:`combine`; counts and the target-free
        row are then zeros, already used).  ``progress(n)``: n more completions scored."""
        landmarks = list(landmarks)
        rows = self._table(landmarks)["rows"]
        wanted = list(dict.fromkeys(list(targets) + [NULL]))
        missing = [t for t in wanted if t not in rows]
        if missing:
            t0 = time.perf_counter()
            compute = self._paper_rows if self.settings.prompt == "paper" else self._statement_rows
            rows.update(compute(missing, landmarks, progress))
            self._save(landmarks, {"model": Path(self.path).name, "command": " ".join(sys.argv), "model_sha256": self.model_hash,
                                   "settings": asdict(self.settings), "seconds": time.perf_counter() - t0,
                                   "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
        shape = (len(targets), len(landmarks))
        if self.settings.prompt == "statements":
            enc = np.array([rows[t]["encoder"] for t in targets]) if self.settings.encoder == "minilm" else None
            score = combine(np.array([rows[t]["statements"] for t in targets]).reshape(shape[0], -1, shape[1]),
                            np.array(rows[NULL]["statements"]), enc, self.settings.pmi_weight)
            return score, np.zeros(shape), np.zeros(len(landmarks)), not missing
        sums = np.array([rows[t]["sum"] for t in targets]).reshape(shape)
        counts = np.array([rows[t]["tokens"] for t in targets]).reshape(shape)
        return sums, counts, np.array(rows[NULL]["sum"]), not missing

    def _paper_rows(self, missing, landmarks, progress) -> Dict[str, dict]:
        sums = np.zeros((len(missing), len(landmarks)))
        comps = [PR.completion(t, l) for t in missing for l in landmarks]
        counts = np.array([len(self.scorer.tokens(c)) for c in comps]).reshape(sums.shape)
        for k in range(self.settings.shuffles):
            p = PR.build(landmarks, self.settings.contexts, np.random.default_rng([self.settings.seed, k]))
            sums += self.scorer.score(p.prefix, comps).reshape(sums.shape)
            if progress:
                progress(len(comps))
        sums /= self.settings.shuffles
        return {t: {"sum": srow.tolist(), "tokens": crow.tolist()} for t, srow, crow in zip(missing, sums, counts)}

    def _statement_rows(self, missing, landmarks, progress) -> Dict[str, dict]:
        """Per sentence, log p(" ... in the l." or " ... on the l." | the words before the
        target): the two prepositions' likelihoods added; and the encoder's similarities."""
        per = np.zeros((len(missing), len(PR.STATEMENTS), len(landmarks)))
        for k, (template, article) in enumerate(PR.STATEMENTS):
            comps = [c for t in missing for c in PR.statement_completions(template, article, t, landmarks)]
            ll = self.scorer.score(PR.statement_prefix(template), comps)
            per[:, k] = np.logaddexp.reduce(ll.reshape(len(missing), len(landmarks), len(PR.PREPOSITIONS)), axis=2)
            if progress:
                progress(len(comps))
        out = {t: {"statements": per[i].tolist()} for i, t in enumerate(missing)}
        if self.settings.encoder == "minilm":
            if self._encoder is None:
                self._encoder = ENC.Encoder()
            named = [t for t in missing if t != NULL]
            for t, row in zip(named, self._encoder.similarity(named, landmarks) if named else []):
                out[t]["encoder"] = row.tolist()
            if NULL in out:
                out[NULL]["encoder"] = [0.0] * len(landmarks)      # unused: the target-free row is the pmi's
        return out

    def probabilities(self, targets: Sequence[str], landmarks: Sequence[str]) -> Tuple[np.ndarray, bool]:
        """(T, L) rows of p over the landmarks for each target, and whether it came from the cache."""
        sums, counts, null, cached = self.scores(targets, landmarks)
        return normalise(sums, counts, null, self.settings), cached
