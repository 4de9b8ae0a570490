"""``prompter-vision-train``: trains the vision network on frames from ``prompter-vision-dataset``.

Losses: L1 on log depth (relative error, as AbsRel measures it), class cross-entropy weighted
by inverse square-root frequency (a spoon must count though the floor covers half the frame),
and boundary BCE. Training reads random crops (the network is fully convolutional, so a crop
teaches the same filters at a quarter of the cost) with horizontal flips. The weights are
written after every epoch, so an interrupted run keeps the last one.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F
from tqdm import tqdm

from .data import DatasetError, TrainingFrames, load_training
from prompter_common.camera import Intrinsics
from prompter_common.profile import load_profile

from .model import CLASSES, ModelError, VisionNet, default_weights, floor_prior, load, save

DEFAULTS = dict(epochs=6, batch=16, crop=160, lr=3e-3, seed=0, threads=2)
BOUNDARY_WEIGHT = 0.5
BOUNDARY_POS = 4.0


def class_weights(classes: np.ndarray) -> torch.Tensor:
    counts = np.bincount(classes.ravel(), minlength=len(CLASSES)).astype(np.float64)
    freq = counts / counts.sum()
    present = freq > 0
    w = np.ones(len(CLASSES))
    w[present] = (freq[present] / np.median(freq[present])) ** -0.5
    return torch.tensor(np.clip(w, 0.1, 10.0), dtype=torch.float32)


def batches(data: TrainingFrames, batch: int, crop: int, rng: np.random.Generator):
    """Random crops (crop x crop of the frame and its floor prior, crop/2 of the targets),
    shuffled, flipped."""
    profile = load_profile(data.profile)
    intrinsics, height = Intrinsics.from_profile(profile), profile.camera.height
    n, H, W = data.rgb.shape[:3]
    c, hc = crop, crop // 2
    order = rng.permutation(n)
    for s in range(0, n - batch + 1, batch):
        idx = order[s:s + batch]
        ys = rng.integers(0, (H - c) // 2 + 1, batch) * 2
        xs = rng.integers(0, (W - c) // 2 + 1, batch) * 2
        rgb = np.stack([data.rgb[i, y:y + c, x:x + c] for i, y, x in zip(idx, ys, xs)])
        prior = np.stack([floor_prior(data.rotations[i], height, intrinsics)[y:y + c, x:x + c]
                          for i, y, x in zip(idx, ys, xs)])
        tgt = [np.stack([a[i, y // 2:y // 2 + hc, x // 2:x // 2 + hc] for i, y, x in zip(idx, ys, xs)])
               for a in (data.depth, data.classes, data.boundary)]
        flip = rng.random(batch) < 0.5
        rgb[flip] = rgb[flip, :, ::-1]
        prior[flip] = prior[flip, :, ::-1]
        for t in tgt:
            t[flip] = t[flip, :, ::-1]
        yield (torch.from_numpy(np.ascontiguousarray(rgb)).permute(0, 3, 1, 2).float(),
               torch.from_numpy(np.ascontiguousarray(prior)),
               torch.from_numpy(np.ascontiguousarray(tgt[0]).astype(np.float32)),
               torch.from_numpy(np.ascontiguousarray(tgt[1]).astype(np.int64)),
               torch.from_numpy(np.ascontiguousarray(tgt[2]).astype(np.float32)))


def losses(out, depth, classes, boundary, weights):
    l_depth = (out["log_depth"] - torch.log(depth.clamp(min=0.05))).abs().mean()
    l_cls = F.cross_entropy(out["logits"], classes, weight=weights)
    l_bnd = F.binary_cross_entropy_with_logits(out["boundary"], boundary,
                                               pos_weight=torch.tensor(BOUNDARY_POS))
    return l_depth, l_cls, l_bnd


def train(data: TrainingFrames, out: Path, epochs: int, batch: int, crop: int, lr: float, seed: int,
          threads: int, info: dict, progress: bool = True, init: VisionNet = None) -> VisionNet:
    """``init``: go on training these weights (a second stage) instead of fresh ones."""
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    rng = np.random.default_rng(seed)
    net = init if init is not None else VisionNet()
    weights = class_weights(data.classes)
    steps = epochs * (len(data) // batch)
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=max(1, steps), pct_start=0.1)
    t0 = time.monotonic()
    for epoch in range(epochs):
        net.train()
        sums, n = np.zeros(3), 0
        bar = tqdm(batches(data, batch, crop, rng), total=len(data) // batch, desc=f"epoch {epoch + 1}/{epochs}",
                   disable=not progress)
        for rgb, prior, depth, classes, boundary in bar:
            parts = losses(net(rgb, prior), depth, classes, boundary, weights)
            loss = parts[0] + parts[1] + BOUNDARY_WEIGHT * parts[2]
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            sums += [p.item() for p in parts]
            n += 1
            bar.set_postfix(depth=f"{sums[0] / n:.3f}", cls=f"{sums[1] / n:.3f}", bnd=f"{sums[2] / n:.3f}")
        net.eval()
        size = save(net, out, {**info, "epochs_done": epoch + 1, "train_s": round(time.monotonic() - t0)})
        print(f"epoch {epoch + 1}: depth {sums[0] / max(n, 1):.3f} class {sums[1] / max(n, 1):.3f} "
              f"boundary {sums[2] / max(n, 1):.3f}; saved {out} ({size / 1e6:.1f} MB) "
              f"after {(time.monotonic() - t0) / 60:.1f} min", flush=True)
    return net


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="prompter-vision-train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", nargs="+", required=True, help="folders made by prompter-vision-dataset")
    parser.add_argument("--out", default=str(default_weights()))
    parser.add_argument("--init", default=None, help="weights to go on training (a second stage), e.g. the shipped ones")
    for k, v in DEFAULTS.items():
        parser.add_argument(f"--{k}", type=type(v), default=v)
    args = parser.parse_args(argv)
    if args.crop % 32 or args.crop <= 0:
        parser.error("--crop must be a positive multiple of 32")
    for d in args.data:
        meta = Path(d) / "meta.json"
        if meta.is_file() and str(json.loads(meta.read_text()).get("split", "")).startswith("valid"):
            parser.error(f"{d} holds held-out frames (a valid split); train on train splits only")
    try:
        data = load_training(args.data)
    except DatasetError as e:
        print(f"prompter-vision-train: {e}", file=sys.stderr)
        return 2
    print(f"{len(data)} frames from {len(args.data)} folders")
    info = {k: getattr(args, k) for k in DEFAULTS} | {"data": [Path(d).name for d in args.data], "frames": len(data),
                                                      "profile": data.profile}
    init = None
    if args.init:
        try:
            init, init_info = load(args.init)
        except (ModelError, OSError) as e:
            print(f"prompter-vision-train: --init: {e}", file=sys.stderr)
            return 2
        info["init"] = init_info
    train(data, Path(args.out), args.epochs, args.batch, args.crop, args.lr, args.seed, args.threads, info, init=init)
    return 0


if __name__ == "__main__":
    sys.exit(main())
