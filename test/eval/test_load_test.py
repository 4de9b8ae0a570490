"""The load test's verdict: medians of the first, second and last windows per node; a step
during warm-up (a model loaded on first use) is not growth, a steady climb is, and a restarted
process is measured from its own start."""
import math

from prompter_eval.load_test import growth


def samples(node, pid, start, end, rss_at, domain="100"):
    return [(float(t), node, domain, pid, rss_at(t)) for t in range(start, end, 10)]


def test_a_node_that_keeps_growing_shows_it_and_a_flat_one_does_not():
    data = samples("vision", 1, 0, 1800, lambda t: 900 + t / 10) + samples("controller", 2, 0, 1800, lambda t: 200.0)
    g = growth(data, 300)
    assert g["controller"] == (200.0, 200.0, 200.0)
    first, second, last = g["vision"]
    assert 910 <= first <= 920 and 940 <= second <= 950 and last - second > 110


def test_a_model_loaded_during_warm_up_is_a_step_not_growth():
    data = samples("collocation", 3, 0, 1800, lambda t: 85.0 if t < 200 else 1050.0)
    first, second, last = growth(data, 300)["collocation"]
    assert first == 85.0 and second == last == 1050.0


def test_a_process_restarted_late_counts_from_its_own_start():
    # the first graph's map node died at 20 min; its successor starts small and stays flat
    data = samples("semantic_map", 1, 0, 1200, lambda t: 300.0) + \
        samples("semantic_map", 7, 1200, 1800, lambda t: 120.0 if t < 1260 else 300.0)
    first, second, last = growth(data, 300)["semantic_map"]
    assert first == second == 300.0 and math.isnan(last)   # neither process ran its last window past its second
