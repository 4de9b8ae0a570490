"""The load test's verdict: medians of the first and last windows, per node, with a restarted
process measured from its own start (its young memory is not growth)."""
from prompter_eval.load_test import growth


def samples(node, pid, start, end, rss_at, domain="100"):
    return [(float(t), node, domain, pid, rss_at(t)) for t in range(start, end, 10)]


def test_a_node_that_keeps_growing_shows_it_and_a_flat_one_does_not():
    data = samples("vision", 1, 0, 1800, lambda t: 900 + t / 10) + samples("controller", 2, 0, 1800, lambda t: 200.0)
    g = growth(data, 300)
    assert g["controller"] == (200.0, 200.0)
    first, last = g["vision"]
    assert 910 <= first <= 920 and last - first > 140


def test_a_process_restarted_late_counts_from_its_own_start():
    # the first graph's map node died at 20 min; its successor starts small and stays flat
    data = samples("semantic_map", 1, 0, 1200, lambda t: 300.0) + \
        samples("semantic_map", 7, 1200, 1800, lambda t: 120.0 if t < 1260 else 300.0)
    first, last = growth(data, 300)["semantic_map"]
    assert first == 300.0 and last == 300.0
