"""The analysis measures on matrices whose answers are known by construction."""
import numpy as np
import pytest

from prompter_common import vocabulary as V
from prompter_eval.collocation_analysis import allowed, analyse, analysed_targets, auc, halves, kl, top_landmarks


def allowed_matrix(targets, landmarks):
    return np.array([[allowed(t, l) for l in landmarks] for t in targets], float)


def test_a_matrix_that_knows_the_rules_scores_high_and_uniform_scores_one():
    targets, lms = list(V.PICKUPABLE), list(V.LANDMARKS)
    ok = allowed_matrix(targets, lms)
    uniform = np.full(ok.shape, 1 / len(lms))
    r = analyse(targets, lms, uniform, None)
    assert r["targets"] == 60                        # the pickupables ALFRED's table puts on a landmark
    assert r["PR"] == pytest.approx(1.0) and r["RR"] == pytest.approx(1.0) and r["AUC"] == pytest.approx(0.5)
    knows = (ok + 1e-3) / (ok + 1e-3).sum(axis=1, keepdims=True)
    r = analyse(targets, lms, knows, None)
    assert r["PR"] > 50 and r["AUC"] == pytest.approx(1.0) and r["TOP1"] == pytest.approx(1.0)
    # with the rule book's ties, the first allowed landmark of the list wins for every target
    assert r["argmax_max_share"] == max(r["argmax"].values()) / 60 and sum(r["argmax"].values()) == 60


def test_a_prior_that_likes_one_word_shows_in_the_argmax():
    targets, lms = list(V.PICKUPABLE), list(V.LANDMARKS)
    p = np.full((len(targets), len(lms)), 1.0)
    p[:, lms.index("Desk")] = 5.0
    r = analyse(targets, lms, p / p.sum(axis=1, keepdims=True), None)
    assert r["argmax"] == {"Desk": 60} and r["argmax_max_share"] == 1.0
    assert r["TOP1"] == pytest.approx(np.mean([allowed(t, "Desk") for t in analysed_targets(targets, lms)]))


def test_the_halves_split_the_targets_the_same_way_every_time():
    names = analysed_targets(V.PICKUPABLE, V.LANDMARKS)
    h = halves(names)
    assert len(h["tuning"]) == len(h["held-out"]) == 30 and not set(h["tuning"]) & set(h["held-out"])
    assert halves(names[::-1]) == h                  # vocabulary order, not the caller's


def test_kl_auc_and_the_top_quarter():
    assert kl(np.array([1.0, 0, 0]), np.array([1.0, 0, 0])) == pytest.approx(0.0)
    assert kl(np.array([1.0, 1.0]), np.array([1.0, 1.0])) == pytest.approx(0.0)
    assert kl(np.array([1.0, 0.0]), np.array([1.0, 1.0])) == pytest.approx(np.log(2))
    assert auc(np.array([3.0, 1.0, 2.0]), np.array([True, False, False])) == 1.0
    assert auc(np.array([1.0, 1.0]), np.array([True, False])) == 0.5
    top = top_landmarks(V.LANDMARKS)
    sizes = {l: len(V.GENERATOR_RECEPTACLE_OBJECTS.get(l, ())) for l in V.LANDMARKS}
    assert min(sizes[l] for l in top) >= max(sizes[l] for l in V.LANDMARKS if l not in top)
    # ALFRED's table: four tables and the counter at 58, the shelf 36, the desk 31, then the dresser 30
    assert top == ["CoffeeTable", "CounterTop", "Desk", "DiningTable", "Shelf", "SideTable"]
    assert top_landmarks(V.LANDMARKS[::-1]) == top[::-1]      # the list's order never changes the set
    # a tie at the cut takes every tied landmark
    assert set(top_landmarks(["CoffeeTable", "CounterTop", "DiningTable", "SideTable"], share=0.25)) == \
        {"CoffeeTable", "CounterTop", "DiningTable", "SideTable"}
