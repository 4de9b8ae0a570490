"""``prompter-vision-eval``: the vision network measured on held-out frames.

- Depth: AbsRel (mean |d - d*| / d*) and RMSE in metres, over every pixel; and AbsRel over
  the pixels of pickupable objects alone (what the agent must reach).
- Instances: mask AP at IoU 0.5 per class (COCO-style all-point interpolation over the
  instances of all frames, ranked by score), averaged over the classes present; ground-truth
  instances under ``MIN_GT_AREA`` pixels are not counted (nothing can be seen of them).
- Small objects: recall at IoU 0.5 of each pickupable class (the objects the agent must find).
- Speed: median milliseconds per frame (network and instance extraction) at ``--threads``.

Last line: ``depth AbsRel x.xxx  mask AP50 y.yy``.
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from typing import Dict, List

import numpy as np
from tqdm import tqdm

from prompter_common import vocabulary as V
from prompter_common.profile import load_profile

from .data import DatasetError, load_frames
from .model import CLASSES, ModelError, Perceiver
from .model import SMALL as SMALL_INDEX          # class index -> pickupable

MIN_GT_AREA = 16                     # pixels at full resolution
SMALL = frozenset(V.PICKUPABLE)


def match(pred: np.ndarray, pred_labels, gt: np.ndarray, gt_classes: np.ndarray):
    """Per predicted instance: (class, score, matched a same-class ground truth at IoU >= 0.5);
    and the ground-truth instances counted, as (class, found)."""
    g_ids, g_area = np.unique(gt, return_counts=True)
    keep = (g_ids > 0) & (g_area >= MIN_GT_AREA)
    g_ids = g_ids[keep]
    g_cls = {int(g): CLASSES[int(np.bincount(gt_classes[gt == g]).argmax())] for g in g_ids}
    g_cls = {g: c for g, c in g_cls.items() if c != "nothing"}
    n_p, n_g = int(pred.max()) + 1, int(gt.max()) + 1
    joint = np.bincount(pred.ravel().astype(np.int64) * n_g + gt.ravel(), minlength=n_p * n_g).reshape(n_p, n_g)
    p_area, gt_area = joint.sum(1), joint.sum(0)
    taken, out = set(), []
    for pid, cls, score in sorted(pred_labels, key=lambda t: -t[2]):
        best, best_iou = None, 0.5
        for g, c in g_cls.items():
            if c != cls or g in taken:
                continue
            inter = joint[pid, g]
            iou = inter / (p_area[pid] + gt_area[g] - inter) if inter else 0.0
            if iou >= best_iou:
                best, best_iou = g, iou
        if best is not None:
            taken.add(best)
        out.append((cls, score, best is not None))
    return out, [(c, g in taken) for g, c in g_cls.items()]


def average_precision(scored: List[tuple], n_gt: int) -> float:
    if n_gt == 0:
        return float("nan")
    if not scored:
        return 0.0
    scored = sorted(scored, key=lambda t: -t[0])
    tp = np.cumsum([t[1] for t in scored])
    fp = np.cumsum([not t[1] for t in scored])
    recall, precision = tp / n_gt, tp / np.maximum(tp + fp, 1)
    precision = np.maximum.accumulate(precision[::-1])[::-1]   # the envelope
    r = np.concatenate([[0.0], recall])
    return float(np.sum((r[1:] - r[:-1]) * precision))


def evaluate(perceiver: Perceiver, frames, progress: bool = True) -> Dict:
    absrel, sq, n_px, ms = 0.0, 0.0, 0, []
    obj_rel, obj_px = 0.0, 0
    scored, n_gt, found = defaultdict(list), defaultdict(int), defaultdict(int)
    for i in tqdm(range(len(frames)), desc="frames", disable=not progress):
        t = time.perf_counter()
        depth, inst, labels = perceiver(frames.rgb[i], frames.rotations[i])
        ms.append((time.perf_counter() - t) * 1000)
        gt_d = frames.depth[i].astype(np.float32)
        absrel += float((np.abs(depth - gt_d) / gt_d).sum())
        sq += float(((depth - gt_d) ** 2).sum())
        n_px += gt_d.size
        obj = SMALL_INDEX[frames.classes[i]]
        obj_rel += float((np.abs(depth - gt_d) / gt_d)[obj].sum())
        obj_px += int(obj.sum())
        preds, gts = match(inst, labels, frames.instances[i].astype(np.int32), frames.classes[i])
        for cls, score, tp in preds:
            scored[cls].append((score, tp))
        for cls, ok in gts:
            n_gt[cls] += 1
            found[cls] += ok
    ap = {c: average_precision(scored[c], n) for c, n in n_gt.items()}
    small = {c: found[c] / n_gt[c] for c in n_gt if c in SMALL}
    small_n = sum(n_gt[c] for c in small)
    return {"abs_rel": absrel / n_px, "rmse": (sq / n_px) ** 0.5, "abs_rel_objects": obj_rel / max(obj_px, 1),
            "ap50": float(np.nanmean(list(ap.values()))),
            "ap50_per_class": ap, "n_gt": dict(n_gt), "small_recall": small,
            "small_recall_all": sum(found[c] for c in small) / max(small_n, 1),
            "ms_median": float(np.median(ms)), "frames": len(frames)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="prompter-vision-eval", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", nargs="+", required=True, help="held-out folders from prompter-vision-dataset")
    parser.add_argument("--weights", default=None, help="default: the shipped weights")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--limit", type=int, default=0, help="measure on the first N frames only")
    args = parser.parse_args(argv)
    try:
        frames = load_frames(args.data, args.limit)
        perceiver = Perceiver(load_profile(frames.profile), args.weights, threads=args.threads)
    except (ModelError, DatasetError) as e:
        print(f"prompter-vision-eval: {e}", file=sys.stderr)
        return 2
    r = evaluate(perceiver, frames)
    print(f"frames {r['frames']}; {r['ms_median']:.1f} ms per frame ({1000 / r['ms_median']:.1f} frames/s, "
          f"{args.threads} thread{'s' if args.threads > 1 else ''})")
    print(f"depth AbsRel {r['abs_rel']:.3f}, RMSE {r['rmse']:.3f} m; "
          f"on pickupable objects AbsRel {r['abs_rel_objects']:.3f}")
    print("mask AP50 per class (ground-truth instances):")
    for c, ap in sorted(r["ap50_per_class"].items(), key=lambda kv: -r["n_gt"][kv[0]]):
        print(f"  {c:20s} {ap:.2f} ({r['n_gt'][c]})")
    print(f"small-object recall at IoU 0.5: {r['small_recall_all']:.2f} over {len(r['small_recall'])} classes; "
          "per class with 10 or more instances:")
    for c, rec in sorted(r["small_recall"].items(), key=lambda kv: kv[1]):
        if r["n_gt"][c] >= 10:
            print(f"  {c:20s} {rec:.2f} ({r['n_gt'][c]})")
    print(f"depth AbsRel {r['abs_rel']:.3f}  mask AP50 {r['ap50']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
