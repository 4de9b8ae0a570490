"""A run's folder, kept so that a crash or a mistake loses nothing (shared by ``prompter-benchmark``
and ``prompter-inprocess``).

- ``episodes.jsonl``: one record per finished episode, each line flushed and fsynced as written.
  A line cut by a crash can only be the last one; it is cut off before anything is appended, so
  the next record starts on a line of its own and that episode runs again.
- ``run.json``: what the run is (runner, scenes, split, the episode list, switches, parameter
  file, code version). ``--resume`` refuses a run whose description differs, naming what
  differs, so old records are never labelled with a new configuration.
- A file, or a folder that holds other things and no run (no ``episodes.jsonl``), is refused:
  ``report.md`` and ``summary.json`` in someone's folder are not overwritten.

Every refusal is a :class:`RunError` whose text is one line. ROS-free.
"""
from __future__ import annotations

import hashlib
import json
import os
import threading
from pathlib import Path
from typing import Dict, List, Optional

RECORDS, RUN = "episodes.jsonl", "run.json"
PACKAGES = ("prompter_common", "prompter_sim_bridge", "prompter_perception", "prompter_mapping", "prompter_llm",
            "prompter_controller", "prompter_eval")


class RunError(Exception):
    """A results folder that cannot be used as asked; the text says why, in one line."""


def code_version() -> str:
    """A hash of the installed packages' Python sources: changes with any edit, in any install."""
    import importlib.util
    h = hashlib.sha256()
    for name in PACKAGES:
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            continue
        root = Path(list(spec.submodule_search_locations)[0])
        for f in sorted(root.rglob("*.py")):
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:12]


def describe(runner: str, scenes: str, split: str, ids: List[str], sets: Dict[str, str],
             params: Optional[str] = None) -> dict:
    """``run.json``'s content: everything that makes two runs' records comparable."""
    text = Path(params).read_text() if params else ""
    return {"runner": runner, "scenes": scenes, "split": split, "episodes": list(ids),
            "sets": dict(sorted(sets.items())), "params": hashlib.sha256(text.encode()).hexdigest()[:12] if params
            else None, "code": code_version()}


class RunLog:
    """The records of the run in ``out`` described by ``run``; ``resume`` continues one there,
    ``retry_errors`` (with ``resume``) drops its run-error records so those episodes run again."""

    def __init__(self, out: Path, run: dict, resume: bool = False, retry_errors: bool = False):
        out = Path(out)
        self.path, self.lock, self.records = out / RECORDS, threading.Lock(), []
        self.torn = False                  # a line cut by a crash was cut off (its episode runs again)
        if out.exists() and not out.is_dir():
            raise RunError(f"--out {out} is a file, not a folder")
        if out.is_dir() and any(out.iterdir()) and not self.path.exists():
            names = ", ".join(sorted(p.name for p in out.iterdir())[:3])
            raise RunError(f"--out {out} holds {names} but no run ({RECORDS}): choose a new or empty folder")
        if self.path.exists():
            if not resume:
                raise RunError(f"{self.path} exists: pass --resume to continue that run, or another --out")
            self._check_same(out / RUN, run)
            self.records = self._read()
            if retry_errors:
                self.records = [r for r in self.records if not r.get("error")]
                self._rewrite()
        out.mkdir(parents=True, exist_ok=True)
        _write_synced(out / RUN, json.dumps(run, indent=1) + "\n")
        self.path.touch()
        self.done = {r["episode"] for r in self.records}

    def add(self, record: dict) -> None:
        with self.lock:
            with open(self.path, "a") as f:
                f.write(json.dumps(record) + "\n")
                f.flush()
                os.fsync(f.fileno())
            self.records.append(record)
            self.done.add(record["episode"])

    @staticmethod
    def _check_same(path: Path, run: dict) -> None:
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError):
            raise RunError(f"--resume: {path} is missing or unreadable, so this cannot be shown to be the same run; "
                           "start a new --out") from None
        differ = [k for k in sorted(set(old) | set(run)) if old.get(k) != run.get(k)]
        if differ:
            said = "; ".join(_difference(k, old.get(k), run.get(k)) for k in differ)
            raise RunError(f"--resume: this is not the run in {path.parent} ({said}); start a new --out")

    def _read(self) -> List[dict]:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):          # the last line was cut mid-write: cut it off
            keep, self.torn = data.rfind(b"\n") + 1, True
            with open(self.path, "r+b") as f:
                f.truncate(keep)
                os.fsync(f.fileno())
            data = data[:keep]
        records = []
        for n, text in enumerate(data.decode("utf-8", "replace").splitlines(), 1):
            if not text.strip():
                continue
            try:
                record = json.loads(text)
            except ValueError:
                record = None
            if not isinstance(record, dict) or not isinstance(record.get("episode"), str):
                raise RunError(f"{self.path}:{n}: not an episode record of this project")
            records.append(record)
        return records

    def _rewrite(self) -> None:
        _write_synced(self.path, "".join(json.dumps(r) + "\n" for r in self.records))


def _write_synced(path: Path, text: str) -> None:
    """Write ``path`` whole or not at all (a temporary file renamed over it, fsynced)."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _difference(key: str, old, new) -> str:
    if isinstance(old, list) and isinstance(new, list):      # the episode list: where it parts
        k = next((i for i, (a, b) in enumerate(zip(old, new)) if a != b), min(len(old), len(new)))
        return f"{key}: {len(old)} -> {len(new)}, first different at {k + 1}"
    if isinstance(old, dict) and isinstance(new, dict):      # the switches: which ones
        keys = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        return f"{key}: " + ", ".join(f"{k}={old.get(k)} -> {new.get(k)}" for k in keys)
    return f"{key}: {_short(old)} -> {_short(new)}"


def _short(value, n: int = 60) -> str:
    text = value if isinstance(value, str) else json.dumps(value)
    return text if len(text) <= n else text[:n - 3] + "..."
