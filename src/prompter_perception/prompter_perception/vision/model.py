"""The learned vision network: one small encoder-decoder from the RGB frame to metric depth,
each pixel's class and the boundaries between instances.

The paper runs a UNet for depth and a Mask R-CNN for instances; to stay well inside 5 frames/s
on this machine's CPU, one small fully convolutional network does both: a stride-2 stem
reads the full 300x300 frame, five stride-2 stages give a 1/32 context, and a UNet decoder
with skips returns to half resolution, where three 1x1 heads predict log depth, the class
logits and an instance-boundary logit. Besides the RGB channels the network reads a fourth: the
floor prior, the inverse depth each pixel would have if it saw the floor, from the camera's
height and tilt (which a robot knows from its joints); a flat-shaded wall says nothing of its
distance, where it meets the floor does. Instances are then the connected regions of one class
that no boundary crosses (:func:`instances_from`; a thin object, boundary throughout, is the
region the cut leaves of it), each with the mean probability of its class as its score.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, List, Tuple

import cv2
import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from prompter_common import vocabulary as V

CLASSES: Tuple[str, ...] = ("nothing",) + tuple(V.OBJECTS)     # index 0: floor, walls, no object
WIDTHS = (16, 32, 64, 128, 128)       # channels at 1/2, 1/4, 1/8, 1/16, 1/32
NEAR, FAR = 0.05, 20.0                # depth range the head can express, m
MIN_AREA = 3                          # a region smaller than this (at half resolution) is noise
# the objects the robot picks up are small and lose the per-pixel argmax to what they lie on:
# their probabilities count this many times (on 300 valid_seen frames: 1 -> small-object
# recall 0.44, AP50 0.408; 3 -> 0.49, 0.413; 10 -> 0.50, 0.389)
SMALL_BOOST = 3.0
SMALL = np.array([c in V.PICKUPABLE for c in CLASSES])
# instances scored (mean class probability) under this are dropped: on 300 valid_seen frames
# small-object detections under 0.4 are 95% false (precision 0.22 -> 0.63, keeping 83% of the
# true ones), and of the other classes' only 4 of 1146 are true
MIN_SCORE = 0.4
MEAN = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1) * 255
STD = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1) * 255


class ModelError(RuntimeError):
    """Missing, foreign or mismatched weights; the message says which and why."""


def _conv(cin: int, cout: int, stride: int = 1, k: int = 3) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, k, stride, k // 2, bias=False), nn.BatchNorm2d(cout),
                         nn.ReLU(inplace=True))


def floor_prior(rotation: np.ndarray, height: float, intrinsics) -> np.ndarray:
    """Inverse depth (1/m) at which each pixel's ray meets the floor, 0 where it never does;
    ``rotation`` is map <- optical frame, ``height`` the camera's above the floor."""
    a = (np.arange(intrinsics.width, dtype=np.float32) - intrinsics.cx) / intrinsics.fx
    b = (np.arange(intrinsics.height, dtype=np.float32) - intrinsics.cy) / intrinsics.fy
    r = np.asarray(rotation, dtype=np.float32)
    down = -(r[2, 0] * a[None, :] + r[2, 1] * b[:, None] + r[2, 2])   # the ray's fall per metre of depth
    return (np.maximum(down, 0.0) / max(float(height), 1e-3)).astype(np.float32)


class VisionNet(nn.Module):
    def __init__(self, n_classes: int = len(CLASSES), widths=WIDTHS, in_channels: int = 4):
        super().__init__()
        self.n_classes, self.widths, self.in_channels = n_classes, tuple(widths), in_channels
        stages, cin = [], in_channels
        for i, w in enumerate(widths):
            # the stem is one conv (it runs at full resolution); deeper stages get two
            stages.append(_conv(cin, w, 2) if i == 0 else nn.Sequential(_conv(cin, w, 2), _conv(w, w)))
            cin = w
        self.encoder = nn.ModuleList(stages)
        ups = []
        for i in range(len(widths) - 1, 0, -1):  # fuse 1/2^(i+1) into the skip at 1/2^i
            ups.append(nn.Sequential(_conv(widths[i] + widths[i - 1], widths[i - 1], k=1),
                                     _conv(widths[i - 1], widths[i - 1])))
        self.decoder = nn.ModuleList(ups)
        self.head = nn.Conv2d(widths[0], 1 + n_classes + 1, 1)

    def forward(self, rgb: torch.Tensor, prior: torch.Tensor = None) -> Dict[str, torch.Tensor]:
        """``rgb``: (B, 3, H, W) float 0-255; ``prior``: (B, H, W) floor prior (networks with four
        input channels). Returns half-resolution ``log_depth`` (B, H/2, W/2), ``logits``
        (B, C, H/2, W/2) and ``boundary`` logits (B, H/2, W/2)."""
        x = (rgb - MEAN.to(rgb)) / STD.to(rgb)
        if self.in_channels == 4:
            x = torch.cat([x, prior[:, None]], 1)
        skips = []
        for stage in self.encoder:
            x = stage(x)
            skips.append(x)
        x = skips.pop()
        for up in self.decoder:
            skip = skips.pop()
            x = F.interpolate(x, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            x = up(torch.cat([x, skip], 1))
        out = self.head(x)
        return {"log_depth": out[:, 0], "logits": out[:, 1:1 + self.n_classes], "boundary": out[:, -1]}


def instances_from(probs: np.ndarray, boundary: np.ndarray, min_area: int = MIN_AREA,
                   min_score: float = 0.0, class_weight: np.ndarray = None) -> Tuple[np.ndarray, List[Tuple[int, str, float]]]:
    """Instance ids and (id, class, score) from class probabilities (C, h, w) and a boolean
    boundary map (h, w): the connected regions of each argmax class (of the probabilities times
    ``class_weight``, (C,)), cut along boundaries, and of a small class also what the cut left
    of it; scored by their mean probability."""
    cls = (probs if class_weight is None else probs * np.asarray(class_weight, probs.dtype)[:, None, None]).argmax(0)
    own = np.take_along_axis(probs, cls[None], 0)[0]
    return regions(cls, own, boundary, min_area, min_score)


def weighted_argmax(logits: torch.Tensor, log_weight: torch.Tensor) -> Tuple[np.ndarray, np.ndarray]:
    """Each pixel's class (argmax of the softmax times the class weights) and that class's
    softmax probability (h, w), from logits (C, h, w). The softmax is taken at the pixels of an
    object only, since the "nothing" class needs no score: a third of the time of a full one."""
    cls = (logits + log_weight.view(-1, 1, 1)).argmax(0).reshape(-1)
    flat = logits.permute(1, 2, 0).reshape(-1, logits.shape[0])  # a view when channels-last
    own = torch.zeros(cls.numel())
    at = torch.nonzero(cls).squeeze(1)
    if at.numel():
        own[at] = torch.softmax(flat[at], 1).gather(1, cls[at, None])[:, 0]
    h, w = logits.shape[1:]
    return cls.reshape(h, w).numpy(), own.reshape(h, w).numpy()


def regions(cls: np.ndarray, own: np.ndarray, boundary: np.ndarray, min_area: int = MIN_AREA,
            min_score: float = 0.0) -> Tuple[np.ndarray, List[Tuple[int, str, float]]]:
    """:func:`instances_from` given each pixel's class and its probability (h, w)."""
    inst = np.zeros(cls.shape, np.int32)
    labels: List[Tuple[int, str, float]] = []

    def add_regions(mask: np.ndarray, c: int):
        # labelled within the mask's bounding box: most classes fill a small part of the frame
        ys, xs = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
        if ys.size == 0:
            return
        box = np.s_[ys[0]:ys[-1] + 1, xs[0]:xs[-1] + 1]
        n, comp, stats, _ = cv2.connectedComponentsWithStats(mask[box].astype(np.uint8), connectivity=4)
        area = stats[:, cv2.CC_STAT_AREA]
        score = np.bincount(comp.ravel(), weights=own[box].ravel(), minlength=n) / np.maximum(area, 1)
        ids = np.zeros(n, np.int32)
        for k in range(1, n):
            if area[k] < min_area or score[k] < min_score:
                continue
            ids[k] = len(labels) + 1
            labels.append((len(labels) + 1, CLASSES[c], float(score[k])))
        new = ids[comp]
        np.copyto(inst[box], new, where=new > 0)

    present = [c for c in np.unique(cls) if c != 0]
    for c in present:
        add_regions((cls == c) & ~boundary, c)
    if labels:  # boundary pixels join the region next to them, so masks are not eroded
        grown = cv2.dilate(inst.astype(np.float32), np.ones((3, 3), np.uint8)).astype(np.int32)
        edge = (inst == 0) & boundary & (cls > 0)
        inst[edge] = grown[edge]
    # a knife or a spoon is one or two cells wide at this resolution, boundary throughout, so
    # the cut leaves nothing of it: a small class's pixels still without an instance are regions
    # of their own (on 300 valid_seen frames knife recall 0.00 -> 0.38, spoon 0.00 -> 0.45,
    # small-object recall 0.49 -> 0.65, AP50 0.461 -> 0.504)
    for c in present:
        if SMALL[c]:
            add_regions((cls == c) & (inst == 0), c)
    return inst, labels


def fold_batch_norms(net: nn.Module) -> nn.Module:
    """A copy of an eval-mode ``net`` with each (Conv2d, BatchNorm2d, ...) block's BatchNorm
    folded into the convolution's weights and bias."""
    import copy
    from torch.nn.utils.fusion import fuse_conv_bn_eval
    net = copy.deepcopy(net).eval()
    for block in net.modules():
        if isinstance(block, nn.Sequential) and len(block) >= 2 and isinstance(block[0], nn.Conv2d) \
                and isinstance(block[1], nn.BatchNorm2d):
            block[0], block[1] = fuse_conv_bn_eval(block[0], block[1]), nn.Identity()
    return net


class Perceiver:
    """The network in inference: an RGB frame and the camera's rotation (map <- optical) in;
    depth, instance ids and labels out, at the frame's own resolution. ``profile`` gives the
    camera's height and intrinsics."""

    def __init__(self, profile, path=None, threads: int = 1, min_score: float = MIN_SCORE,
                 small_boost: float = SMALL_BOOST):
        from prompter_common.camera import Intrinsics
        torch.set_num_threads(max(1, int(threads)))
        self.net, self.info = load(path or default_weights())
        self.min_score = min_score
        self.class_weight = np.where(SMALL, float(small_boost), 1.0).astype(np.float32)
        self.log_weight = torch.from_numpy(np.log(self.class_weight))
        self.height, self.intrinsics = profile.camera.height, Intrinsics.from_profile(profile)
        # each BatchNorm folded into the convolution before it (inference only: the statistics
        # are fixed), and channels-last, which lets oneDNN pick its faster kernels on this CPU:
        # the same output to float rounding in less time (docs/results/perception.md, "Speed")
        self.net = fold_batch_norms(self.net).to(memory_format=torch.channels_last)

    @torch.no_grad()
    def __call__(self, rgb: np.ndarray, rotation: np.ndarray):
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"expected an (H, W, 3) uint8 image, got {rgb.dtype} {rgb.shape}")
        h, w = rgb.shape[:2]
        if (h, w) != (self.intrinsics.height, self.intrinsics.width):
            raise ValueError(f"a {w}x{h} image from a {self.intrinsics.width}x{self.intrinsics.height} camera")
        x = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float()
        prior = torch.from_numpy(floor_prior(rotation, self.height, self.intrinsics))[None]
        out = self.net(x.contiguous(memory_format=torch.channels_last), prior)
        depth = torch.exp(out["log_depth"][:, None]).clamp(NEAR, FAR)
        depth = F.interpolate(depth, size=(h, w), mode="bilinear", align_corners=False)[0, 0].numpy()
        cls, own = weighted_argmax(out["logits"][0], self.log_weight)
        boundary = (out["boundary"][0] > 0).numpy()
        inst, labels = regions(cls, own, boundary, min_score=self.min_score)
        inst = cv2.resize(inst, (w, h), interpolation=cv2.INTER_NEAREST)
        return depth.astype(np.float32), inst, labels


def default_weights() -> Path:
    return Path(__file__).resolve().parent.parent / "data" / "vision" / "vision.safetensors"


def save(net: VisionNet, path, info: dict) -> int:
    """Weights (float16) and buffers (BatchNorm statistics) with the class list; returns bytes."""
    from safetensors.torch import save_file
    state = {k: (v.to(torch.float16) if v.is_floating_point() else v).contiguous()
             for k, v in net.state_dict().items()}
    meta = {"classes": json.dumps(CLASSES), "widths": json.dumps(net.widths), "in_channels": str(net.in_channels),
            "info": json.dumps(info)}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    save_file(state, str(tmp), metadata=meta)
    tmp.replace(path)
    return path.stat().st_size


def load(path) -> Tuple[VisionNet, dict]:
    from safetensors import safe_open
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"no vision weights at {path}; train them with prompter-vision-train")
    try:
        with safe_open(str(path), framework="pt") as f:
            meta = f.metadata() or {}
            state = {k: f.get_tensor(k) for k in f.keys()}
    except Exception as e:  # safetensors raises its own types for a truncated or foreign file
        raise ModelError(f"{path}: not a weights file ({e})") from None
    if "classes" not in meta:
        raise ModelError(f"{path}: not a vision weights file (no class list in its metadata)")
    if tuple(json.loads(meta["classes"])) != CLASSES:
        raise ModelError(f"{path} was trained for another class list than this vocabulary's")
    net = VisionNet(widths=json.loads(meta.get("widths", json.dumps(WIDTHS))), in_channels=int(meta.get("in_channels", 3)))
    own = net.state_dict()
    if set(state) != set(own) or any(own[k].shape != v.shape for k, v in state.items()):
        raise ModelError(f"{path}: its tensors do not fit this network")
    net.load_state_dict({k: v.to(own[k].dtype) for k, v in state.items()})
    net.eval()
    return net, json.loads(meta.get("info", "{}"))
