"""The collocation prompt as the paper builds it: template, shuffled landmarks, natural names
with articles, in/on, context sentences from outside the vocabulary."""
import re

import numpy as np
import pytest

from prompter_common import vocabulary as V
from prompter_llm import prompt as PR
from prompter_llm.collocation import Settings


def words(text):
    return set(re.findall(r"[a-z]+", text.lower())) - {"a", "an", "of", "the"}


def test_context_pairs_share_no_word_with_the_vocabulary():
    vocab = set().union(*(words(V.natural_name(c)) | words(c) for c in V.OBJECTS))
    pairs = set().union(*(words(f"{o} {l}") for o, _, l in PR.CONTEXTS))
    assert len(PR.CONTEXTS) == 10 and not pairs & vocab, pairs & vocab


def test_the_prefix_lists_every_landmark_once_in_a_seeded_random_order():
    lms = list(V.LANDMARKS)
    p = PR.build(lms, 10, np.random.default_rng([0, 3]))
    query = p.prefix.rsplit(". ", 1)[-1]
    assert query.startswith("If I can search from ") and query.endswith(", I might find")
    listed = query[len("If I can search from "):-len(", I might find")].replace(" and ", ", ").split(", ")
    assert sorted(listed) == sorted(PR.phrase(l) for l in lms)
    assert p.prefix.count("I might find") == 11                       # 10 contexts + the query
    again = PR.build(lms, 10, np.random.default_rng([0, 3]))
    other = PR.build(lms, 10, np.random.default_rng([0, 4]))
    assert again.prefix == p.prefix and other.prefix != p.prefix
    assert PR.build(lms, 0, np.random.default_rng(0)).prefix.startswith("If I can search from ")


def test_completions_say_classes_as_people_do():
    assert PR.completion("Apple", "Fridge") == " an apple in a fridge."
    assert PR.completion("AlarmClock", "CounterTop") == " an alarm clock on a counter."
    assert PR.completion("ToyRobot", "SideTable") == " a toy robot on a side table."   # not in the vocabulary
    assert PR.completion("something", "Drawer") == " something in a drawer."


def test_statements_end_where_a_place_follows_and_take_both_prepositions():
    prefix = PR.statement_prefix("In most homes, {target} is usually kept")
    comps = PR.statement_completions("In most homes, {target} is usually kept", "the", "AlarmClock", ["Fridge", "CounterTop"])
    assert prefix == "In most homes,"
    assert comps == [" an alarm clock is usually kept in the fridge.", " an alarm clock is usually kept on the fridge.",
                     " an alarm clock is usually kept in the counter.", " an alarm clock is usually kept on the counter."]
    assert PR.statement_completions("In the house, there is {target}", "a", "something", ["Sofa"]) == \
        [" something in a sofa.", " something on a sofa."]
    # every statement has words before the target (the shared prefix) and names it once
    assert all(PR.statement_prefix(t) and t.count("{target}") == 1 for t, _ in PR.STATEMENTS)
    assert {a for _, a in PR.STATEMENTS} == {"a", "the"}


def test_the_combined_score_takes_off_the_target_free_row_and_weighs_members_equally():
    from prompter_llm.collocation import combine, standardised
    rng = np.random.default_rng(0)
    statements, null = rng.normal(size=(3, 2, 5)), rng.normal(size=(2, 5))
    s = combine(statements, null, None, 0.5)
    assert np.allclose(s.mean(axis=1), 0) and np.allclose(s.std(axis=1), 1)
    # a landmark the model likes whatever the object (the target-free row) loses that liking
    liked = statements.copy()
    liked[:, :, 2] += 3.0
    null_liked = null.copy()
    null_liked[:, 2] += 6.0
    assert np.allclose(combine(liked, null_liked, None, 0.5), s)
    # the encoder is one member among the sentences
    enc = rng.normal(size=(3, 5))
    expected = standardised((standardised(statements[:, 0] - 0.5 * null[0]) +
                             standardised(statements[:, 1] - 0.5 * null[1]) + standardised(enc)) / 3)
    assert np.allclose(combine(statements, null, enc, 0.5), expected)


def test_each_prompt_has_its_own_temperature_unless_one_is_set():
    assert Settings().softmax_temperature == 0.75 and Settings(prompt="paper").softmax_temperature == 1.0
    assert Settings(temperature=2.0).softmax_temperature == 2.0


def test_bad_settings_are_refused():
    for bad in ({"shuffles": 0}, {"contexts": 11}, {"normalisation": "max"}, {"temperature": -1},
                {"prompt": "poem"}, {"encoder": "bert"}, {"pmi_weight": 1.5}):
        with pytest.raises(ValueError):
            Settings(**bad)
