"""prompter-map-bench runs on real simulator frames and prints its summary line."""
import re

from prompter_eval import map_bench as bench


def test_bench_prints_both_sizes(capsys):
    assert bench.main(["--frames", "4", "--runs", "1", "--episode", "procedural/Kitchen/0"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert re.search(r"map update .*: 12 m [\d.]+ ms  20 m [\d.]+ ms  \(median of 4 frames\)", last), last
