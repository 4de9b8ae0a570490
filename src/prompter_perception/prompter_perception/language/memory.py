"""Recall of the training annotations: what the annotators who wrote the nearest goals asked for.

The heads generalise; the memory remembers.  Every training goal's embedding (the fine-tuned
encoder's pooled vector) is kept, and a parse's score adds, per field, ``WEIGHT`` times the log
of ``FLOOR`` plus the share of its value among the ``K`` most similar training goals (cosine
similarity, weighted by a softmax at temperature ``TAU``; kNN-LM's idea, Khandelwal et al. 2020).
Annotators reuse their phrasings ("put a clean spoon on the table"), and for such goals the
labels of the same words in training say more than a head trained across all of them.

To stay small the embeddings are projected on their first ``DIM`` principal axes and stored as
int8 (21 025 goals: 1.3 MB).  Only goals are kept: with steps the query still finds the goal
nearest in meaning, and a memory of goal + steps readings as well scored no higher on valid_seen
with steps (89.1%) at ten times the embedding time.
"""
from __future__ import annotations

from typing import Dict, List

import torch

from .data import FIELDS

# The memory breaks the heads' close calls and no more: a value none of the neighbours has
# costs at most WEIGHT * log((1 + FLOOR) / FLOOR) = 0.76 nats against one they all have.
# Measured with the shipped weights, exact match (valid_seen 820 goals / the same + steps / 300
# template instructions over every allowed tuple / the first 21 procedural rooms and houses):
#   no memory                 81.3% / 89.0% / 77.0% / 36 of 42
#   these values              82.3% / 89.4% / 74.7% / 35 of 42
#   FLOOR 1e-3, WEIGHT 0.5    82.3% / 89.1% / 64.0% / 30 of 42 (ALFRED's habits, a mug called a
#                             cup, overrule what the procedural text says)
K, TAU, WEIGHT, DIM = 16, 0.05, 0.25, 64
FLOOR = 0.05
PREFIX = "memory."


class Memory:
    """The stored goals as tensors: ``mean`` (E,), ``axes`` (E, DIM), ``codes`` (N, DIM) int8,
    ``scale`` (1,), and one (N,) class-index tensor per field (``label.<field>``)."""

    def __init__(self, tensors: Dict[str, torch.Tensor], n_classes: Dict[str, int]):
        missing = [k for k in ("mean", "axes", "codes", "scale") + tuple(f"label.{f}" for f in FIELDS)
                   if k not in tensors]
        if missing:
            raise ValueError(f"the memory lacks {missing}")
        self.mean, self.axes = tensors["mean"].float(), tensors["axes"].float()
        keys = tensors["codes"].float() * tensors["scale"].float()
        self.keys = torch.nn.functional.normalize(keys, dim=1)
        self._keys_t = self.keys.T.contiguous()          # (DIM, N): each parse's product reads it in order
        self.labels = {f: tensors[f"label.{f}"].long() for f in FIELDS}
        self.n_classes = n_classes

    def project(self, pooled: torch.Tensor) -> torch.Tensor:
        return torch.nn.functional.normalize((pooled.float() - self.mean) @ self.axes, dim=1)

    def log_share(self, pooled: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Per field, (B, classes) log of each value's share among the nearest training goals."""
        sim = self.project(pooled) @ self._keys_t
        top, which = sim.topk(min(K, sim.shape[1]), dim=1)
        w = torch.softmax(top / TAU, dim=1)
        out = {}
        for f in FIELDS:
            share = torch.zeros(len(pooled), self.n_classes[f]).scatter_add_(1, self.labels[f][which], w)
            out[f] = torch.log(share + FLOOR)
        return out


def build(pooled: torch.Tensor, targets: List[List[int]]) -> Dict[str, torch.Tensor]:
    """The memory's tensors from the training goals' pooled embeddings (N, E) and their class
    indices per field (N lists in ``FIELDS`` order)."""
    pooled = pooled.float()
    mean = pooled.mean(0)
    dim = min(DIM, pooled.shape[0] - 1, pooled.shape[1])
    _, _, axes = torch.pca_lowrank(pooled - mean, q=dim, center=False, niter=6)
    projected = (pooled - mean) @ axes
    scale = projected.abs().max().clamp(min=1e-8) / 127
    t = {"mean": mean.half(), "axes": axes.half(), "scale": scale.reshape(1),
         "codes": torch.round(projected / scale).clamp(-127, 127).to(torch.int8)}
    y = torch.tensor(targets, dtype=torch.int16)
    t.update({f"label.{f}": y[:, j].contiguous() for j, f in enumerate(FIELDS)})
    return t
