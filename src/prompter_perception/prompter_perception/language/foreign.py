"""Instructions the parser cannot understand, for choosing and checking ``min_confidence``.

``samples(n, seed)``: half gibberish (letters, keyboard runs, English words in no order), half
household instructions in German, French, Spanish, Japanese and Chinese, built from templates
and small word lists (the parser was trained on English only). ``prompter-language-refusal``
prints the confidences of ALFRED goals and of these, and what a threshold refuses of each.
"""
from __future__ import annotations

import random
from typing import List

# (verb template, {object}, {place}) per language; the words are the household classes ALFRED uses
LANGUAGES = {
    "de": (["Stell {o} in {p}.", "Leg {o} auf {p}.", "Bring {o} zu {p}.", "Wasch {o} und stell es in {p}.",
            "Erhitze {o} und leg es auf {p}.", "Kühl {o} und bring es zu {p}.", "Schau dir {o} unter der Lampe an."],
           ["den Apfel", "das Messer", "die Tasse", "die Kartoffel", "die Kerze", "das Buch", "den Becher", "die Vase"],
           ["den Kühlschrank", "den Tisch", "die Schublade", "das Regal", "die Spüle", "das Sofa", "den Schrank"]),
    "fr": (["Mets {o} dans {p}.", "Pose {o} sur {p}.", "Apporte {o} à {p}.", "Lave {o} et range-le dans {p}.",
            "Chauffe {o} puis pose-le sur {p}.", "Refroidis {o} et mets-le sur {p}.", "Regarde {o} sous la lampe."],
           ["la pomme", "le couteau", "la tasse", "la pomme de terre", "la bougie", "le livre", "le vase"],
           ["le réfrigérateur", "la table", "le tiroir", "l'étagère", "l'évier", "le canapé", "le placard"]),
    "es": (["Pon {o} en {p}.", "Deja {o} sobre {p}.", "Lleva {o} a {p}.", "Lava {o} y ponlo en {p}.",
            "Calienta {o} y déjalo en {p}.", "Enfría {o} y ponlo en {p}.", "Mira {o} bajo la lámpara."],
           ["la manzana", "el cuchillo", "la taza", "la papa", "la vela", "el libro", "el florero"],
           ["el refrigerador", "la mesa", "el cajón", "el estante", "el fregadero", "el sofá", "el armario"]),
    "ja": (["{o}を{p}に入れてください。", "{o}を{p}に置いて。", "{o}を洗って{p}に置いてください。",
            "{o}を温めて{p}に置いて。", "{o}を冷やして{p}に入れて。", "電気スタンドをつけて{o}を見て。"],
           ["りんご", "ナイフ", "カップ", "じゃがいも", "ろうそく", "本", "花瓶"],
           ["冷蔵庫", "テーブル", "引き出し", "棚", "流し", "ソファ", "戸棚"]),
    "zh": (["把{o}放进{p}。", "把{o}放在{p}上。", "把{o}洗干净放到{p}里。", "把{o}加热后放在{p}上。",
            "把{o}冰一下再放进{p}。", "打开台灯看看{o}。"],
           ["苹果", "刀", "杯子", "土豆", "蜡烛", "书", "花瓶"],
           ["冰箱", "桌子", "抽屉", "架子", "水槽", "沙发", "柜子"]),
}
WORDS = ("the of and to in is you that it he was for on are as with his they at be this have from or one "
         "had by word but not what all were we when your can said there use an each which she do how their "
         "if will up other about out many then them these so some her would make like him into time has look "
         "two more write go see number no way could people my than first water been call who oil its now find").split()
ROWS = ("qwertyuiop", "asdfghjkl", "zxcvbnm", "1234567890")


def _gibberish(rng: random.Random) -> str:
    kind = rng.randrange(3)
    if kind == 0:              # letters and spaces
        return "".join(rng.choice("abcdefghijklmnopqrstuvwxyz      ") for _ in range(rng.randint(4, 60))).strip() or "x"
    if kind == 1:              # runs along a keyboard row
        return " ".join(rng.choice(ROWS)[rng.randrange(4):][:rng.randint(3, 9)] for _ in range(rng.randint(1, 5)))
    return " ".join(rng.choice(WORDS) for _ in range(rng.randint(2, 12))).capitalize() + "."


def _foreign(rng: random.Random) -> str:
    templates, objects, places = LANGUAGES[rng.choice(sorted(LANGUAGES))]
    return rng.choice(templates).format(o=rng.choice(objects), p=rng.choice(places))


def samples(n: int = 1000, seed: int = 0) -> List[str]:
    rng = random.Random(seed)
    return [_gibberish(rng) if k % 2 == 0 else _foreign(rng) for k in range(n)]


def alfred_goals(root: str, split: str, every: int = 1) -> List[str]:
    """The goal annotations of every ``every``-th trajectory of an ALFRED split."""
    from .data import load_split
    trajectories: dict = {}
    for ex in load_split(root, split):          # in sorted path order, annotations together
        trajectories.setdefault(ex.source.split("#")[0], []).append(ex.goal)
    return [g for goals in list(trajectories.values())[::every] for g in goals]


def main(argv=None) -> int:
    """``prompter-language-refusal``: what a ``min_confidence`` refuses of ALFRED's goals and of
    1000 instructions the parser cannot understand."""
    import argparse
    import sys

    import numpy as np

    from .parser import LearnedParser
    ap = argparse.ArgumentParser(prog="prompter-language-refusal", description=main.__doc__.split(": ", 1)[1])
    ap.add_argument("--alfred-root", required=True, help="an ALFRED download (json_2.1.0/)")
    ap.add_argument("--split", action="append", default=[], help="ALFRED split(s) (default train)")
    ap.add_argument("--every", type=int, default=1, help="every k-th trajectory of each split")
    ap.add_argument("--threshold", type=float, default=None, help="min_confidence to test (default the controller's)")
    a = ap.parse_args(argv)
    if a.threshold is None:
        from prompter_common.switches import SWITCHES
        a.threshold = float(SWITCHES["min_confidence"].default)
    parser = LearnedParser(threads=1)

    def confidences(texts):
        return np.array([p.confidence for i in range(0, len(texts), 32) for p in parser.parse_batch(texts[i:i + 32])])

    from .data import DataError
    try:
        sets = [(f"{s} goals", alfred_goals(a.alfred_root, s, a.every)) for s in (a.split or ["train"])]
    except DataError as e:
        print(f"prompter-language-refusal: {e}", file=sys.stderr)
        return 2
    for name, texts in sets + [("not understandable", samples())]:
        c = confidences(texts)
        print(f"{name}: {len(c)}, confidence min {c.min():.3f} 1st percentile {np.percentile(c, 1):.3f} "
              f"median {np.median(c):.3f}; refused at {a.threshold:g}: {int((c < a.threshold).sum())} "
              f"({100 * (c < a.threshold).mean():.1f}%)", flush=True)
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main())
