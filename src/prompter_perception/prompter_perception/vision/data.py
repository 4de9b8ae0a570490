"""Frames written by ``prompter-vision-dataset``, loaded for training and measuring.

Targets are kept at the network's output resolution (half the frame): depth, class and
instance boundary (a pixel whose right or lower neighbour belongs to another instance).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import List, Sequence

import numpy as np

from prompter_common.camera import optical_rotation

from .model import CLASSES


class DatasetError(RuntimeError):
    pass


@dataclass
class Frames:
    rgb: np.ndarray          # (N, H, W, 3) uint8
    depth: np.ndarray        # (N, H, W) float16, metres (full resolution; halved for training)
    classes: np.ndarray      # (N, H, W) uint8, index into CLASSES
    instances: np.ndarray    # (N, H, W) int16
    scenes: List[str]
    rotations: np.ndarray    # (N, 3, 3) camera rotation, map <- optical
    profile: str             # the robot profile the frames were rendered with

    def __len__(self):
        return len(self.rgb)


def boundaries(instances: np.ndarray) -> np.ndarray:
    """Pixels whose right or lower neighbour is another instance (bool, same shape)."""
    b = np.zeros(instances.shape, bool)
    b[..., :, :-1] |= instances[..., :, :-1] != instances[..., :, 1:]
    b[..., :-1, :] |= instances[..., :-1, :] != instances[..., 1:, :]
    return b


def half(a: np.ndarray) -> np.ndarray:
    """Every other pixel: the label at the centre of the network's output cell."""
    return a[..., 1::2, 1::2]


def half_boundaries(instances: np.ndarray) -> np.ndarray:
    """A half-resolution cell is on a boundary if any of its four pixels is."""
    b = boundaries(instances)
    h, w = b.shape[-2] // 2 * 2, b.shape[-1] // 2 * 2
    b = b[..., :h, :w]
    return b[..., 0::2, 0::2] | b[..., 1::2, 0::2] | b[..., 0::2, 1::2] | b[..., 1::2, 1::2]


def load_frames(dirs: Sequence[str], limit: int = 0) -> Frames:
    """All shards of the given dataset folders (checked against this vocabulary's classes and
    for one robot profile)."""
    parts = {"rgb": [], "depth": [], "classes": [], "instances": []}
    scenes: List[str] = []
    rotations: List[np.ndarray] = []
    profiles = set()
    for d in dirs:
        d = Path(d)
        meta_path = d / "meta.json"
        if not meta_path.is_file():
            raise DatasetError(f"{d}: no meta.json; make frames with prompter-vision-dataset")
        meta = json.loads(meta_path.read_text())
        if tuple(meta.get("classes", ())) != CLASSES:
            raise DatasetError(f"{d}: made with another class list than this vocabulary's")
        profiles.add(meta["profile"])
        index = [json.loads(line) for line in (d / "index.jsonl").read_text().splitlines() if line.strip()]
        by_shard = {}
        for m in index:
            by_shard.setdefault(m["shard"], []).append(m)
        shards = sorted(d.glob("frames-*.npz"))
        if not shards:
            raise DatasetError(f"{d}: no frames-*.npz shards")
        for s in shards:
            with np.load(s) as z:
                for k in parts:
                    parts[k].append(z[k])
            metas = by_shard.get(int(s.stem.split("-")[1]), [])
            if len(metas) != len(parts["rgb"][-1]):
                raise DatasetError(f"{s}: index.jsonl lists {len(metas)} frames, the shard holds {len(parts['rgb'][-1])}")
            scenes += [m["scene"] for m in metas]
            rotations += [optical_rotation(m["pose"][2], m["horizon"]) for m in metas]
            if limit and len(scenes) >= limit:
                break
        if limit and len(scenes) >= limit:
            break
    if len(profiles) > 1:
        raise DatasetError(f"frames of several robot profiles ({', '.join(sorted(profiles))}); use one")
    n = min(limit, len(scenes)) if limit else len(scenes)
    return Frames(**{k: np.concatenate(v)[:n] for k, v in parts.items()}, scenes=scenes[:n],
                  rotations=np.asarray(rotations[:n], np.float32), profile=profiles.pop())


@dataclass
class TrainingFrames:
    rgb: np.ndarray          # (N, H, W, 3) uint8
    depth: np.ndarray        # (N, H/2, W/2) float16
    classes: np.ndarray      # (N, H/2, W/2) uint8
    boundary: np.ndarray     # (N, H/2, W/2) bool
    rotations: np.ndarray    # (N, 3, 3)
    profile: str

    def __len__(self):
        return len(self.rgb)


def load_training(dirs: Sequence[str]) -> TrainingFrames:
    """Frames with half-resolution targets, shard by shard (a third of the memory of full ones)."""
    parts = {"rgb": [], "depth": [], "classes": [], "boundary": [], "rotations": []}
    profiles = set()
    for d in dirs:
        f = load_frames([d])
        profiles.add(f.profile)
        parts["rotations"].append(f.rotations)
        parts["rgb"].append(f.rgb)
        parts["depth"].append(np.ascontiguousarray(half(f.depth)))
        parts["classes"].append(np.ascontiguousarray(half(f.classes)))
        parts["boundary"].append(half_boundaries(f.instances))
        del f
    if len(profiles) > 1:
        raise DatasetError(f"frames of several robot profiles ({', '.join(sorted(profiles))}); use one")
    return TrainingFrames(**{k: np.concatenate(v) for k, v in parts.items()}, profile=profiles.pop())
