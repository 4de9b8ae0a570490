"""Noisy vision: ground truth degraded by a seeded, documented error model.

Robustness can be measured before learned vision exists by turning one knob, ``strength``
(0 = ground truth, 1 = the strongest level below).  Per frame, at strength s:

- depth: Gaussian noise of standard deviation s * (0.002 + 0.01 d^2) m at depth d (a
  structured-light sensor's error grows with the square of the distance); invalid pixels stay 0;
- missed small objects: an instance of fewer than MISS_AREA pixels is dropped with probability s;
- eroded masks: every mask loses round(s * ERODE_PX) pixels at its border;
- split masks: with probability s * SPLIT_P an instance is cut in two by a line through its
  centre, the far part a new instance of the same class (a detector's two fragments);
- class confusions: with probability s * CONFUSE_P an instance is labelled as another class of
  its group in ``data/similar_classes.json`` (a knife for a butter knife, a mug for a cup).

Frames are degraded in the order they arrive with one generator seeded once, so the same
episode gives the same noisy frames.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Dict, List, Tuple

import cv2
import numpy as np

MISS_AREA = 60        # pixels: instances smaller than this may be missed
ERODE_PX = 3          # border pixels lost at full strength
SPLIT_P = 0.15        # chance per instance of a split at full strength
CONFUSE_P = 0.2       # chance per instance of a confused class at full strength


@lru_cache(maxsize=1)
def similar_groups() -> Dict[str, List[str]]:
    """class -> the other classes of its confusion group."""
    groups = json.loads((Path(__file__).parent / "data" / "similar_classes.json").read_text())["groups"]
    out: Dict[str, List[str]] = {}
    for g in groups:
        for c in g:
            out[c] = [o for o in g if o != c]
    return out


@dataclass
class NoiseModel:
    strength: float = 0.5
    seed: int = 0

    def __post_init__(self):
        if not 0.0 <= self.strength <= 1.0:
            raise ValueError(f"noise strength must be in [0, 1], got {self.strength}")
        self.rng = np.random.default_rng(self.seed)

    def apply(self, depth: np.ndarray, instances: np.ndarray, labels: Dict[int, str]
              ) -> Tuple[np.ndarray, np.ndarray, Dict[int, str]]:
        """One frame's (depth m float32, instance ids int32, id -> class), degraded."""
        s, rng = self.strength, self.rng
        depth = depth.astype(np.float32, copy=True)
        valid = depth > 0
        sigma = s * (0.002 + 0.01 * depth[valid] ** 2)
        depth[valid] = np.maximum(depth[valid] + rng.normal(0.0, 1.0, sigma.shape).astype(np.float32) * sigma, 1e-3)
        out = instances.astype(np.int32, copy=True)
        labels = dict(labels)
        next_id = int(max(labels, default=0)) + 1
        k = int(round(s * ERODE_PX))
        kernel = np.ones((2 * k + 1, 2 * k + 1), np.uint8) if k else None
        for iid in sorted(labels):
            mask = out == iid
            area = int(mask.sum())
            if area == 0:
                continue
            if area < MISS_AREA and rng.random() < s:
                out[mask], _ = 0, labels.pop(iid)
                continue
            if kernel is not None:
                kept = cv2.erode(mask.astype(np.uint8), kernel).astype(bool)
                out[mask & ~kept] = 0
                mask = kept
            if mask.sum() > 2 * MISS_AREA and rng.random() < s * SPLIT_P:
                ys, xs = np.nonzero(mask)
                angle = rng.uniform(0, np.pi)
                side = (xs - xs.mean()) * np.cos(angle) + (ys - ys.mean()) * np.sin(angle)
                out[ys[np.abs(side) < 1.0], xs[np.abs(side) < 1.0]] = 0      # the cut
                far = side >= 1.0
                out[ys[far], xs[far]] = next_id
                labels[next_id] = labels[iid]
                next_id += 1
            others = similar_groups().get(labels.get(iid, ""), [])
            if others and rng.random() < s * CONFUSE_P:
                labels[iid] = others[int(rng.integers(len(others)))]
        present = set(np.unique(out).tolist())
        return depth, out, {i: c for i, c in labels.items() if i in present}
