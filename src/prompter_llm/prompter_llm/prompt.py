"""The collocation prompt of the paper (docs/design.md §7), as text.

"If I can search from [LANDMARKS], I might find [n_t] [PREP] [n_l]."  The landmarks are listed
in a random order (one order per shuffle), each class said as people say it, with an article
("CounterTop" -> "a counter"), and PREP is "in" or "on" per landmark.  Before the query come
context sentences of the same form, built from object-landmark pairs outside the vocabulary
(``data/contexts.json``), so the model sees the sentence's form and none of the answers.

The shared prefix (contexts + "If I can search from ..., I might find") is the same for every
(target, landmark) of a shuffle; only the completion " [n_t] [PREP] [n_l]." differs, which is
what lets the scorer compute the prefix once.  Names and prepositions come from
``prompter_common``'s data files, so a new robot or house vocabulary is a data change.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import List, Sequence, Tuple

import numpy as np

from prompter_common.vocabulary import natural_name, preposition, with_article

QUERY = "If I can search from {landmarks}, I might find"
COMPLETION = " {target} {prep} {landmark}."
CONTEXTS: Tuple[Tuple[str, str, str], ...] = tuple(
    tuple(p) for p in json.loads((Path(__file__).parent / "data" / "contexts.json").read_text())["pairs"])


def phrase(cls: str) -> str:
    """A class as said with its article: 'AlarmClock' -> 'an alarm clock' (unknown names too)."""
    return with_article(natural_name(cls))


def listing(phrases: Sequence[str]) -> str:
    """'a, b and c'."""
    phrases = list(phrases)
    return phrases[0] if len(phrases) == 1 else ", ".join(phrases[:-1]) + " and " + phrases[-1]


def completion(target: str, landmark: str) -> str:
    """' an apple in a fridge.': the part scored after the prefix (``target`` may be a phrase
    already, as the target-free 'something')."""
    said = target if target == "something" else phrase(target)
    return COMPLETION.format(target=said, prep=preposition(landmark), landmark=phrase(landmark))


@dataclass(frozen=True)
class Prompt:
    """One shuffle's prompt: the shared prefix and the landmarks it lists."""
    prefix: str
    landmarks: Tuple[str, ...]


def build(landmarks: Sequence[str], n_contexts: int, rng: np.random.Generator) -> Prompt:
    """The prompt of one shuffle: ``n_contexts`` context sentences (a random choice and order
    of the pairs, each listing the context landmarks in a random order), then the query with
    ``landmarks`` in a random order."""
    if not 0 <= n_contexts <= len(CONTEXTS):
        raise ValueError(f"contexts must be 0 to {len(CONTEXTS)}, got {n_contexts}")
    sentences: List[str] = []
    if n_contexts:
        pairs = [CONTEXTS[i] for i in rng.permutation(len(CONTEXTS))[:n_contexts]]
        places = sorted({lm for _, _, lm in pairs})
        for obj, prep, lm in pairs:
            order = [places[i] for i in rng.permutation(len(places))]
            sentences.append(QUERY.format(landmarks=listing(order)) + f" {obj} {prep} {lm}.")
    order = [landmarks[i] for i in rng.permutation(len(landmarks))]
    query = QUERY.format(landmarks=listing([phrase(l) for l in order]))
    return Prompt(" ".join(sentences + [query]), tuple(landmarks))


# -- the default prompt: statements of where a thing is -------------------------------------------
# Sentences that end where a place would follow, each scored with " in the <landmark>." and
# " on the <landmark>." (the model chooses the preposition: the two likelihoods are added), with
# "a" instead of "the" where the sentence introduces the place.  No list of landmarks comes
# before, so no position in a list biases the model and no shuffles are needed; averaging eleven
# phrasings (five written and measured first, six more after; none dropped for its score) keeps
# one sentence's taste in words from deciding
# (docs/results/collocation.md has each one's measures).
STATEMENTS: Tuple[Tuple[str, str], ...] = (
    ("In most homes, {target} is usually kept", "the"),
    ("You can often find {target}", "the"),
    ("After using {target}, I put it back", "the"),
    ("In the house, there is {target}", "a"),
    ("I was looking for {target} and found it", "the"),
    ("When I walked into the room, I saw {target}", "the"),
    ("Someone left {target}", "the"),
    ("The photo shows {target} lying", "a"),
    ("Where is {target}? It is", "the"),
    ("Mom asked me to get {target}. I found it", "the"),
    ("In the kitchen, the bedroom or the bathroom, there is {target}", "a"),
)
PREPOSITIONS = ("in", "on")


def statement_prefix(template: str) -> str:
    """The words before the target: the part every target's completions share."""
    return template.split("{target}")[0].rstrip()


def statement_completions(template: str, article: str, target: str, landmarks: Sequence[str]) -> List[str]:
    """' an apple is usually kept in the fridge.', ' ... on the fridge.', ... for each landmark
    (both prepositions, landmark by landmark), scored after :func:`statement_prefix`."""
    said = target if target == "something" else phrase(target)
    rest = " " + template.format(target=said)[len(statement_prefix(template)):].lstrip()
    place = (lambda l: "the " + natural_name(l)) if article == "the" else (lambda l: phrase(l))
    return [f"{rest} {prep} {place(l)}." for l in landmarks for prep in PREPOSITIONS]
