"""``prompter-language-train``: fine-tune the parser on ALFRED's train annotations.

Reproduces the shipped weights (``prompter_perception/data/language/parser.safetensors``) from
the data on a CPU, and last embeds every training goal into the parser's memory (``memory.py``;
``--memory-only`` does just that for weights already trained).  Every annotation is one example
per epoch, read either as its goal alone or as goal + step-by-step instructions (drawn anew each
epoch), so one network serves both of the paper's input rows.  The weights are written after
every epoch (atomically), so an interrupted run keeps its last finished epoch.
"""
from __future__ import annotations

import argparse
import os
import random
import sys
import time
from pathlib import Path

import torch
from torch import nn

from . import memory, model as M
from .data import FIELDS, HEADS, DataError, load_split
from .parser import DEFAULT_WEIGHTS, join


def batches(lengths, batch_size: int, rng: random.Random):
    """Index batches of similar length (little padding), in random order."""
    order = list(range(len(lengths)))
    rng.shuffle(order)
    chunk = batch_size * 50
    out = []
    for i in range(0, len(order), chunk):
        part = sorted(order[i:i + chunk], key=lambda k: lengths[k])
        out += [part[j:j + batch_size] for j in range(0, len(part), batch_size)]
    rng.shuffle(out)
    return out


def train(examples, out: Path, epochs: int = 4, batch_size: int = 32, lr: float = 1e-4, head_lr: float = 1e-3,
          steps_share: float = 0.5, seed: int = 0, log=print) -> dict:
    from tqdm import tqdm
    from transformers import get_linear_schedule_with_warmup
    torch.manual_seed(seed)
    rng = random.Random(seed)
    labels = M.Labels.from_examples(examples)
    net = M.ParserNet(labels)
    tok = M.tokenizer()
    forms = {False: [e.goal for e in examples], True: [join(e.goal, e.steps) for e in examples]}
    ids = {k: tok(v, truncation=True, max_length=M.MAX_TOKENS)["input_ids"] for k, v in forms.items()}
    targets = torch.tensor([[labels.index[h][e.label(h)] for h in HEADS] for e in examples])
    head_params = [p for n, p in net.named_parameters() if n.startswith("heads.")]
    body_params = [p for n, p in net.named_parameters() if p.requires_grad and not n.startswith("heads.")]
    opt = torch.optim.AdamW([{"params": body_params, "lr": lr}, {"params": head_params, "lr": head_lr}],
                            weight_decay=0.01)
    per_epoch = -(-len(examples) // batch_size)
    sched = get_linear_schedule_with_warmup(opt, int(0.06 * per_epoch * epochs), per_epoch * epochs)
    loss_fn = nn.CrossEntropyLoss()
    start = time.monotonic()
    for epoch in range(epochs):
        net.train()
        with_steps = [rng.random() < steps_share for _ in examples]
        seqs = [ids[s][k] for k, s in enumerate(with_steps)]
        total, n = 0.0, 0
        bar = tqdm(batches([len(s) for s in seqs], batch_size, rng), desc=f"epoch {epoch + 1}/{epochs}",
                   unit="batch", file=sys.stderr, mininterval=10)
        for batch in bar:
            enc = tok.pad({"input_ids": [seqs[k] for k in batch]}, return_tensors="pt")
            logits = net(enc["input_ids"], enc["attention_mask"])
            y = targets[batch]
            loss = sum(loss_fn(logits[h], y[:, j]) for j, h in enumerate(HEADS))
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total, n = total + float(loss.detach()), n + 1
            bar.set_postfix(loss=f"{total / n:.3f}")
        elapsed = time.monotonic() - start
        info = {"epochs_done": epoch + 1, "epochs": epochs, "examples": len(examples), "seed": seed, "lr": lr,
                "head_lr": head_lr, "batch_size": batch_size, "steps_share": steps_share,
                "train_seconds": round(elapsed, 1), "torch_threads": torch.get_num_threads()}
        tmp = out.with_suffix(".partial")
        size = M.save(net, labels, tmp, info)
        os.replace(tmp, out)
        log(f"epoch {epoch + 1}/{epochs}: mean loss {total / max(n, 1):.4f}, {elapsed / 60:.1f} min so far, "
            f"weights {size / 1e6:.1f} MB -> {out}")
    return add_memory(net, labels, examples, out, info, tok, log)


@torch.no_grad()
def add_memory(net: M.ParserNet, labels: M.Labels, examples, out: Path, info: dict, tok=None, log=print,
               batch_size: int = 64) -> dict:
    """Embed every training goal with the trained encoder and write the weights again with
    that memory (``memory.py``); returns the info, with the memory's size and time."""
    from tqdm import tqdm
    tok = tok or M.tokenizer()
    start = time.monotonic()
    net.eval()
    goals = [e.goal for e in examples]
    order = sorted(range(len(goals)), key=lambda k: len(goals[k]))      # little padding
    pooled = torch.zeros(len(goals), net.encoder.config.hidden_size)
    for i in tqdm(range(0, len(order), batch_size), desc="memory", unit="batch", file=sys.stderr, mininterval=10):
        part = order[i:i + batch_size]
        enc = tok([goals[k] for k in part], truncation=True, max_length=M.MAX_TOKENS, padding=True,
                  return_tensors="pt")
        pooled[part] = net.pool(enc["input_ids"], enc["attention_mask"])
    targets = [[labels.index[f][e.label(f)] for f in FIELDS] for e in examples]
    info = dict(info, memory_goals=len(goals), memory_seconds=round(time.monotonic() - start, 1))
    tmp = out.with_suffix(".partial")
    size = M.save(net, labels, tmp, info, memory.build(pooled, targets))
    os.replace(tmp, out)
    log(f"memory of {len(goals)} training goals in {info['memory_seconds']:.0f} s; "
        f"weights {size / 1e6:.1f} MB -> {out}")
    return info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0].strip("`: "))
    ap.add_argument("--alfred-root", required=True, help="ALFRED data root (json_2.1.0/<split>/... below it)")
    ap.add_argument("--split", default="train", help="split to train on (never a valid split)")
    ap.add_argument("--out", default=str(DEFAULT_WEIGHTS), help="weights file to write")
    ap.add_argument("--epochs", type=int, default=4)
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--lr", type=float, default=1e-4, help="encoder learning rate")
    ap.add_argument("--head-lr", type=float, default=1e-3, help="classification heads' learning rate")
    ap.add_argument("--steps-share", type=float, default=0.5,
                    help="share of examples read with their step-by-step instructions each epoch")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=os.cpu_count(), help="torch CPU threads")
    ap.add_argument("--memory-only", action="store_true",
                    help="keep the trained weights at --out and only build their memory of the training goals anew")
    args = ap.parse_args(argv)
    if args.split.startswith(("valid", "test")):
        print(f"refusing to train on {args.split!r}: the valid and test splits are for measuring", file=sys.stderr)
        return 2
    torch.set_num_threads(args.threads)
    try:
        examples = load_split(args.alfred_root, args.split)
        print(f"{len(examples)} annotations from {args.split}", flush=True)
        if args.memory_only:
            net, labels, info, _ = M.load(args.out)
            unknown = sorted({e.parse() for e in examples} - set(labels.tuples))
            if unknown:
                raise M.ModelError(f"{args.out} was not trained on this split (it never saw {unknown[0]})")
            add_memory(net, labels, examples, Path(args.out), info)
            return 0
        info = train(examples, Path(args.out), args.epochs, args.batch_size, args.lr, args.head_lr,
                     args.steps_share, args.seed)
    except (DataError, M.ModelError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: the weights of the last finished epoch are kept", file=sys.stderr)
        return 130
    print(f"trained in {info['train_seconds'] / 60:.1f} min ({info['epochs']} epochs, {info['examples']} annotations)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
