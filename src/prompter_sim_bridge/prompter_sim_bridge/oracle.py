"""``search=oracle``: where the scene has each target now, by landmark class.

Ground truth, for one use only: the upper bound of the semantic search (the controller asks it
through ``sim/oracle_collocation`` with ``search=oracle`` and never otherwise).  A target's row
counts its instances resting, through any movable receptacle (an apple on a plate on the
counter), on or in each landmark class; a sliced class counts the whole objects it is cut from
(the pieces do not exist before the knife).  Every landmark keeps a small floor, so the search
still ends somewhere when the target sits on none of the landmarks asked about.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from prompter_common import vocabulary as V

from .world.scene import Scene

FLOOR = 1e-3     # the weight every landmark keeps, against one instance's weight of 1


def placement_rows(scene: Scene, targets: Sequence[str], landmarks: Sequence[str]) -> np.ndarray:
    """(T, L) p(target | landmark) rows from the scene's placements; unknown names raise
    ``UnknownClassError`` (a ValueError), as the language model's service refuses them, and so
    do empty lists."""
    if not targets or not landmarks:
        raise ValueError("targets and landmarks must both be non-empty")
    for name in list(targets) + list(landmarks):
        V.check_class(name)
    asked = frozenset(landmarks)
    out = np.full((len(targets), len(landmarks)), FLOOR)
    for i, target in enumerate(targets):
        whole = V.SLICED_FROM.get(target, target)
        for o in scene.objects:
            if o.cls in (target, whole):
                lm = next((h.cls for h in scene.holders(o) if h.cls in asked), None)
                if lm is not None:
                    out[i, list(landmarks).index(lm)] += 1.0
    return out / out.sum(axis=1, keepdims=True)
