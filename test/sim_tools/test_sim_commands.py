"""The simulator's commands: benchmark line format and the scene picture."""
import re
import subprocess
import sys
from pathlib import Path

BIN = Path(sys.prefix) / "bin"


def test_sim_bench_prints_the_ratio_line():
    proc = subprocess.run([BIN / "prompter-sim-bench", "--steps", "20", "--runs", "1"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    m = re.fullmatch(r"steps/s: ([\d.]+)  render-only/s: ([\d.]+)  ratio: ([\d.]+)", last)
    assert m, last
    assert float(m.group(1)) > 0 and float(m.group(2)) > 0


def test_sim_bench_on_alfred_scenes_defaults_to_a_valid_seen_episode_and_names_bad_ids():
    from helpers import SHARED
    import pytest
    if not (SHARED / "alfred" / "json_2.1.0").is_dir():
        pytest.skip("no ALFRED data")
    base = [BIN / "prompter-sim-bench", "--scenes", "alfred", "--alfred-root", str(SHARED / "alfred"),
            "--steps", "5", "--runs", "1"]
    proc = subprocess.run(base, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1].startswith("steps/s: ")
    bad = subprocess.run(base + ["--episode", "procedural/Kitchen/0"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "unknown episode id" in bad.stderr and "Traceback" not in bad.stderr


def test_sim_show_writes_a_picture(tmp_path):
    out = tmp_path / "scene.png"
    proc = subprocess.run([BIN / "prompter-sim-show", "--episode", "procedural/Bedroom/2", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20_000


def test_sim_show_rejects_an_unknown_episode(tmp_path):
    proc = subprocess.run([BIN / "prompter-sim-show", "--episode", "procedural/Attic/1", "--out", str(tmp_path / "x.png")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "unknown episode id" in proc.stderr
