"""The learned instruction parser: the shipped weights on ALFRED's valid_seen, and every kind of
bad input answered with a parse error or a low-confidence parse, never a crash."""
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from prompter_common import vocabulary as V
from prompter_perception.language.data import load_split
from prompter_perception.language.evaluate import evaluate
from prompter_perception.language.parser import DEFAULT_WEIGHTS, LearnedParser, ParseError

ALFRED = Path(__file__).resolve().parents[2].parent / "shared" / "alfred"


@pytest.fixture(scope="module")
def parser():
    return LearnedParser(DEFAULT_WEIGHTS)


def test_the_shipped_weights_fit_the_size_limit_and_were_trained_on_train_only(parser):
    assert DEFAULT_WEIGHTS.stat().st_size <= 30e6
    assert parser.info["examples"] > 20000          # ALFRED's train annotations, not a valid split
    assert parser.memory is not None and parser.info["memory_goals"] == parser.info["examples"]


@pytest.mark.skipif(not ALFRED.is_dir(), reason="needs ../shared/alfred")
def test_goal_only_parses_of_valid_seen_are_mostly_exact(parser):
    r = evaluate(parser, load_split(ALFRED, "valid_seen"), steps=False)
    assert r["n"] == 820
    assert r["exact"] >= 81.5, r          # 82.3% measured at release (FILM's BERTs: 81.5%; without the memory 81.3%)


def test_plain_instructions_give_their_task(parser):
    cases = {
        "Put a chilled apple on the counter.": ("pick_cool_then_place_in_recep", "Apple", "CounterTop", ""),
        "Put two pencils in a drawer.": ("pick_two_obj_and_place", "Pencil", "Drawer", ""),
        "Look at a bowl under the light of a desk lamp.": ("look_at_obj_in_light", "Bowl", "", ""),
        "Rinse off a mug and put it in the coffee maker.": ("pick_clean_then_place_in_recep", "Mug", "CoffeeMachine", ""),
        # a combination no ALFRED annotation asks for, but its task rules allow
        "Put a bar of soap in the sink.": ("pick_and_place_simple", "SoapBar", "SinkBasin", ""),
    }
    for text, want in cases.items():
        p = parser.parse(text)
        t = p.task
        assert (t.task_type, t.object_target, t.parent_target, t.mrecep_target) == want, text
        assert p.task.subtasks and p.confidence > 0.5
    lamp = parser.parse("Look at a bowl under the light of a desk lamp.").task
    assert lamp.toggle_target == "DeskLamp" and lamp.subtasks[-1] == ("DeskLamp", "ToggleObjectOn")


def test_candidates_are_what_alfreds_rules_allow(parser):
    cands = set(parser.labels.candidates)
    assert ("pick_and_place_simple", "SoapBar", "SinkBasin", "", "False") in cands
    assert ("pick_and_place_simple", "SoapBar", "SinkBasin", "", "False") not in set(parser.labels.tuples)
    assert not any(t[1] == "Mug" and t[4] == "True" for t in cands)                 # no sliced mug
    assert not any(t[0] == "pick_and_place_simple" and t[3] for t in cands)         # no movable receptacle
    assert not any(t[0] == "pick_heat_then_place_in_recep" and t[2] == "Microwave" for t in cands)


def test_empty_text_is_a_clear_error(parser):
    for text in ("", "   ", "?!.,"):
        with pytest.raises(ParseError, match="empty"):
            parser.parse(text)


def test_nonsense_other_languages_and_unknown_objects_parse_with_low_confidence(parser):
    clear = parser.parse("Put a chilled apple on the counter.").confidence
    for text in ("qwz vlorp snerk", "冷やしたリンゴをカウンターに置いてください", "Put the giraffe on the trampoline."):
        p = parser.parse(text)
        assert p.task.task_type in V.TASK_TYPES and p.task.subtasks
        assert p.confidence < clear, (text, p.confidence)


def test_a_huge_instruction_is_truncated_not_fatal(parser):
    p = parser.parse("Put a chilled apple on the counter. " * 600)       # about 21 000 characters
    assert p.task.task_type == "pick_cool_then_place_in_recep"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.text(max_size=300))
def test_any_text_gets_a_plan_or_a_parse_error(parser, text):
    try:
        p = parser.parse(text)
    except ParseError:
        assert not any(c.isalnum() for c in text)
        return
    t = p.task
    assert t.task_type in V.TASK_TYPES and 0.0 <= p.confidence <= 1.0 and t.subtasks
    # only combinations seen in training or allowed by the task rules are proposed
    assert (t.task_type, t.object_target, t.parent_target, t.mrecep_target, str(t.sliced)) in set(parser.labels.candidates)
