"""Semantic search core: goal sampling from collocation x landmark layers, searched areas,
frontier fallback, providers, the order of opening containers."""
import numpy as np
import pytest

from prompter_common import vocabulary as V
from prompter_controller.grid import GridFrame
from prompter_controller.semantic_search import (LLMProvider, RandomProvider, StatisticsProvider, UniformProvider,
                                                 container_order, frontier, make_provider, mark_searched,
                                                 nearest_frontier, next_search_goal, sample_goal,
                                                 target_probability, unseen_mass)

FRAME = GridFrame(0.05, (0.0, 0.0))


def fixed(table):
    """An llm-style provider answering p(target | landmark) from a table."""
    return LLMProvider(lambda targets, landmarks: np.array([[table.get(l, 0.0) for l in landmarks]]))


def layers():
    fridge, table = np.zeros((60, 60)), np.zeros((60, 60))
    fridge[5:10, 5:10] = 100.0                 # 25 cells
    table[40:55, 40:55] = 100.0                # 225 cells: bigger must not mean likelier
    return {"Fridge": fridge, "DiningTable": table}


def draws(prob, seed, n=400):
    rng = np.random.default_rng(seed)
    return [sample_goal(prob, rng) for _ in range(n)]


def test_goals_concentrate_on_the_landmark_with_the_highest_collocation():
    provider = fixed({"Fridge": 0.9, "DiningTable": 0.1})
    prob = target_probability("Apple", layers(), provider)
    assert prob.sum() == pytest.approx(1.0)
    assert prob[5:10, 5:10].sum() == pytest.approx(0.9)          # each layer normalised by its sum
    goals = draws(prob, 0)
    share = np.mean([r < 10 and c < 10 for r, c in goals])
    assert 0.85 < share < 0.95
    assert all(prob[g] > 0 for g in goals)


def test_searched_areas_are_masked_out():
    searched = np.zeros((60, 60), bool)
    searched[:30, :30] = True                  # the fridge has been looked at
    prob = target_probability("Apple", layers(), fixed({"Fridge": 0.9, "DiningTable": 0.1}), searched)
    assert prob[searched].sum() == 0
    assert all(r >= 40 and c >= 40 for r, c in draws(prob, 1, 50))


def test_sampling_is_seeded():
    prob = target_probability("Apple", layers(), UniformProvider())
    assert draws(prob, 7, 30) == draws(prob, 7, 30)
    assert draws(prob, 7, 30) != draws(prob, 8, 30)


def test_providers():
    lm = ["Fridge", "CounterTop", "Sofa"]
    assert np.allclose(UniformProvider()("Apple", lm), 1 / 3)
    r = RandomProvider(seed=3)
    p = r("Apple", lm)
    assert p.sum() == pytest.approx(1.0) and len(set(np.round(p, 6))) == 3
    assert np.allclose(p, RandomProvider(seed=3)("Apple", lm))                 # seeded
    assert not np.allclose(p, RandomProvider(seed=4)("Apple", lm))
    assert not np.allclose(p, r("Mug", lm))                                     # per target
    # a pair keeps its weight whatever the landmark order
    q = r("Apple", lm[::-1])
    assert np.allclose(q[::-1], p)
    calls = []
    weight = {"Fridge": 2.0, "CounterTop": 1.0, "Sofa": 1.0, "Bowl": 5.0}
    llm = LLMProvider(lambda t, l: calls.append((t, l)) or np.array([[weight.get(x, 0.5) for x in l]]))
    assert np.allclose(llm("Apple", lm), [0.5, 0.25, 0.25]) and np.allclose(llm("Apple", lm), [0.5, 0.25, 0.25])
    # the service is asked once, with the prompt's whole landmark list, and a subset is renormalised
    assert calls == [(["Apple"], list(V.LANDMARKS))]
    assert np.allclose(llm("Apple", ["Fridge", "Sofa"]), [2 / 3, 1 / 3]) and len(calls) == 1
    # a receptacle outside the 24 landmarks: the receptacle list, asked once more
    assert np.allclose(llm("Apple", ["Fridge", "Bowl"]), [2 / 7, 5 / 7])
    assert calls[-1] == (["Apple"], list(V.COLLOCATION_LISTS["receptacles"])) and len(calls) == 2
    assert isinstance(make_provider("random", seed=1), RandomProvider)
    with pytest.raises(ValueError):
        make_provider("llm")
    with pytest.raises(ValueError):
        make_provider("oracle")


def test_nothing_mapped_falls_back_to_the_nearest_frontier():
    explored = np.zeros((80, 80), bool)
    explored[10:70, 10:70] = True
    obstacles = np.zeros_like(explored)
    trav = np.ones_like(explored)
    assert frontier(explored, obstacles).sum() == 4 * 60 - 4
    empty = {"Fridge": np.zeros((80, 80))}
    goal, how = next_search_goal("Apple", empty, UniformProvider(), np.zeros_like(explored), explored, obstacles,
                                 trav, (40, 36), FRAME, np.random.default_rng(0))
    assert how == "frontier" and goal == (40, 10)          # the nearest edge at least 1 m away
    # only frontier nearer than 1 m: the nearest one still
    small = np.zeros_like(explored)
    small[30:50, 30:50] = True
    assert nearest_frontier(small, obstacles, trav, (40, 36), FRAME) == (40, 30)
    assert next_search_goal("Apple", {}, UniformProvider(), explored, np.ones_like(explored), obstacles, trav,
                            (40, 40), FRAME, np.random.default_rng(0)) == (None, "none")


def test_the_mass_of_unmapped_landmarks_sends_the_search_to_the_frontier():
    """A house: the fridge room is mapped, the counter is not, and a spatula belongs by the
    counter. The frontier is chosen as often as the unmapped landmarks' collocation says."""
    explored = np.zeros((60, 60), bool)
    explored[:, :30] = True                    # the mapped half; the frontier is column 29
    obstacles, trav, nothing = np.zeros_like(explored), np.ones_like(explored), np.zeros_like(explored)
    mapped = {"Fridge": layers()["Fridge"]}
    names = ["Fridge", "CounterTop", "Sofa"]
    provider = fixed({"Fridge": 0.2, "CounterTop": 0.7, "Sofa": 0.1})
    assert unseen_mass("Spatula", mapped, provider, names) == pytest.approx(0.8)
    rng = np.random.default_rng(0)
    kinds = [next_search_goal("Spatula", mapped, provider, nothing, explored, obstacles, trav, (30, 10), FRAME, rng,
                              landmarks=names) for _ in range(300)]
    frontier_share = np.mean([how == "frontier" for _, how in kinds])
    assert 0.72 < frontier_share < 0.88
    assert all(goal[1] == 29 for goal, how in kinds if how == "frontier")
    assert all(5 <= goal[0] < 10 and 5 <= goal[1] < 10 for goal, how in kinds if how == "semantic")
    # the fridge searched: what is left of the mapped mass is nothing, so always the frontier
    searched = np.zeros_like(explored)
    searched[:20, :20] = True
    assert {next_search_goal("Spatula", mapped, provider, searched, explored, obstacles, trav, (30, 10), FRAME,
                             rng, landmarks=names)[1] for _ in range(20)} == {"frontier"}
    # a searched frontier is not a goal again; without the vocabulary, the paper's rule
    searched = np.zeros_like(explored)
    searched[:, 25:] = True
    assert next_search_goal("Spatula", mapped, provider, searched, explored, obstacles, trav, (30, 10), FRAME,
                            rng, landmarks=names)[1] == "semantic"
    assert {next_search_goal("Spatula", mapped, provider, nothing, explored, obstacles, trav, (30, 10), FRAME,
                             rng)[1] for _ in range(50)} == {"semantic"}


def test_mark_searched_covers_the_view_cone_within_range():
    searched = np.zeros((100, 100), bool)
    mark_searched(searched, FRAME, (2.525, 2.525, 0.0), 60.0, 1.5)               # facing +x
    assert searched[50, 70] and not searched[50, 30] and not searched[50, 85]   # ahead, behind, too far
    assert searched[55, 70] and not searched[70, 60]                            # 14 deg vs 63 deg off axis


def test_containers_are_opened_most_likely_first():
    provider = fixed({"Fridge": 0.6, "Cabinet": 0.3, "Drawer": 0.1})
    found = [("cab_near", "Cabinet"), ("drawer", "Drawer"), ("fridge", "Fridge"), ("cab_far", "Cabinet"),
             ("table", "DiningTable")]
    assert container_order("Apple", found, provider) == ["fridge", "cab_near", "cab_far", "drawer"]
    assert container_order("Apple", [("t", "DiningTable")], provider) == []


def test_the_rule_book_and_the_training_statistics():
    lm = ["Fridge", "Sofa", "CounterTop"]
    assert np.allclose(make_provider("allowed")("Apple", lm), [0.5, 0.0, 0.5])       # ALFRED's table
    assert np.allclose(make_provider("allowed")("Pillow", ["Fridge", "Microwave"]), 0.5)  # placed on neither
    stats = StatisticsProvider({"Apple": {"Fridge": 9, "CounterTop": 1}})
    assert np.allclose(stats("Apple", lm), [10 / 13, 1 / 13, 2 / 13])                 # one count added per pair
    assert np.allclose(stats("AppleSliced", lm), stats("Apple", lm))                   # a slice: where its whole was
    assert np.allclose(stats("Mug", lm), 1 / 3)                                        # never seen: equal
    shipped = make_provider("statistics")
    assert isinstance(shipped, StatisticsProvider)
    # the shipped table knows that apples are kept in fridges more than on sofas
    row = shipped("Apple", lm)
    assert row[0] > row[1] and row[2] > row[1]
    assert make_provider("oracle", llm=lambda t, l: np.ones((1, len(l)))).query is not None
