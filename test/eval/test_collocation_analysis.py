"""The analysis measures on matrices whose answers are known by construction."""
import numpy as np
import pytest

from prompter_common import vocabulary as V
from prompter_eval.collocation_analysis import analyse, auc, kl, top_landmarks


def allowed_matrix(targets, landmarks):
    return np.array([[V.can_place(t, l) for l in landmarks] for t in targets], float)


def test_a_matrix_that_knows_the_rules_scores_high_and_uniform_scores_one():
    targets, lms = list(V.PICKUPABLE), list(V.LANDMARKS)
    allowed = allowed_matrix(targets, lms)
    uniform = np.full(allowed.shape, 1 / len(lms))
    r = analyse(targets, lms, uniform, None)
    assert r["PR"] == pytest.approx(1.0) and r["RR"] == pytest.approx(1.0) and r["AUC"] == pytest.approx(0.5)
    knows = (allowed + 1e-3) / (allowed + 1e-3).sum(axis=1, keepdims=True)
    r = analyse(targets, lms, knows, None)
    assert r["PR"] > 50 and r["AUC"] == pytest.approx(1.0) and r["TOP1"] == pytest.approx(1.0)
    assert len(r["top_landmarks"]) == 6 and "CounterTop" in r["top_landmarks"]


def test_kl_auc_and_the_top_quarter():
    assert kl(np.array([1.0, 0, 0]), np.array([1.0, 0, 0])) == pytest.approx(0.0)
    assert kl(np.array([1.0, 1.0]), np.array([1.0, 1.0])) == pytest.approx(0.0)
    assert kl(np.array([1.0, 0.0]), np.array([1.0, 1.0])) == pytest.approx(np.log(2))
    assert auc(np.array([3.0, 1.0, 2.0]), np.array([True, False, False])) == 1.0
    assert auc(np.array([1.0, 1.0]), np.array([True, False])) == 0.5
    top = top_landmarks(V.LANDMARKS)
    sizes = {l: len(V.RECEPTACLE_OBJECTS.get(l, ())) for l in V.LANDMARKS}
    assert min(sizes[l] for l in top) >= max(sizes[l] for l in V.LANDMARKS if l not in top)
