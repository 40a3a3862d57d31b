"""python3 -m dlppf.detect train|export ...: the compact detector's training and ONNX export.

  train  --data DIR --out MODEL_DIR [--minutes M] [--threads T] [--seed S] [--max-images N] [--resume]
         trains on DIR/train_pbr (dlppf simulate detector-train), validates on a held-out tenth of it
         every epoch (early stopping when the validation loss has not improved for 3 epochs), keeps
         MODEL_DIR/checkpoint.pt (resumable) and writes MODEL_DIR/compact.onnx + compact.json.
  export --checkpoint FILE --out MODEL_DIR   the ONNX model and its sidecar from a checkpoint.
"""
import argparse
import json
import pathlib
import sys
import time

import numpy as np
import torch

from . import compact
from .data import FORMAT_VERSION, NUM_CLASSES, DataError, augment, load_split

INPUT_SIZE = (320, 240)  # width, height of the network input (the top view, resized)


def _bar(done, total, start, extra):
    frac = min(1.0, done / max(1e-9, total))
    eta = (time.time() - start) * (1 - frac) / max(frac, 1e-9)
    filled = int(30 * frac)
    sys.stderr.write(f"\rtrain [{'#' * filled}{'.' * (30 - filled)}] {100 * frac:5.1f}% {extra} eta {eta:5.0f} s")
    sys.stderr.flush()


def export(model, out_dir, meta):
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model.eval()
    x = torch.zeros(1, 3, INPUT_SIZE[1], INPUT_SIZE[0])
    tmp = out / "compact.onnx.tmp"
    torch.onnx.export(model, x, str(tmp), opset_version=11, input_names=["image"],
                      output_names=["semantic", "center", "offset"])
    tmp.replace(out / "compact.onnx")
    sidecar = {"format": "dlppf-detector-1", "version": FORMAT_VERSION, "arch": "compact",
               "classes": list(range(1, NUM_CLASSES + 1)), "input_width": INPUT_SIZE[0],
               "input_height": INPUT_SIZE[1], "stride": compact.STRIDE, "mean": compact.MEAN, "std": compact.STD,
               "center_threshold": 0.3, **meta}
    tmp = out / "compact.json.tmp"
    tmp.write_text(json.dumps(sidecar, indent=1) + "\n")
    tmp.replace(out / "compact.json")


def train(args):
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    images, maps, ids, _ = load_split(args.data, "train_pbr", INPUT_SIZE, args.max_images)
    n = len(images)
    n_val = max(1, n // 10)
    order = rng.permutation(n)
    val, tr = order[:n_val], order[n_val:]
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model = compact.CompactDetector()
    opt = torch.optim.Adam(model.parameters(), lr=2e-3)
    state = {"epoch": 0, "iterations": 0, "seconds": 0.0, "best": float("inf"), "stale": 0, "history": []}
    ckpt = out / "checkpoint.pt"
    if args.resume and ckpt.exists():
        saved = torch.load(ckpt)
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["optimizer"])
        state = saved["state"]
        rng = np.random.default_rng(args.seed + state["iterations"])
    budget = args.minutes * 60.0
    start = time.time() - state["seconds"]
    batch = 8
    val_x = compact.normalise(images[val])
    val_t = compact.targets(maps[val], [ids[i] for i in val])
    while True:
        model.train()
        perm = rng.permutation(tr)
        for b in range(0, len(perm) - batch + 1, batch):
            sel = perm[b:b + batch]
            aug = [augment(images[i], maps[i], rng) for i in sel]
            x = compact.normalise(np.stack([a[0] for a in aug]))
            t = compact.targets(np.stack([a[1] for a in aug]), [ids[i] for i in sel])
            loss, parts = compact.loss(model(x), t)
            opt.zero_grad()
            loss.backward()
            opt.step()
            state["iterations"] += 1
            elapsed = time.time() - start
            if not args.quiet:
                _bar(elapsed, budget, start, f"loss {loss.item():.3f}")
            if elapsed > budget or (args.max_iterations and state["iterations"] >= args.max_iterations):
                break
        state["epoch"] += 1
        model.eval()
        with torch.no_grad():
            val_loss = float(compact.loss(model(val_x), val_t)[0])
        state["history"].append({"epoch": state["epoch"], "iterations": state["iterations"], "val_loss": val_loss,
                                 "train_loss": float(loss.item())})
        state["seconds"] = time.time() - start
        if val_loss < state["best"]:
            state["best"], state["stale"] = val_loss, 0
            torch.save(model.state_dict(), out / "best.pt")
        else:
            state["stale"] += 1
        tmp = out / "checkpoint.pt.tmp"
        torch.save({"model": model.state_dict(), "optimizer": opt.state_dict(), "state": state}, tmp)
        tmp.replace(ckpt)
        done = state["seconds"] > budget or state["stale"] >= 3 or (
            args.max_iterations and state["iterations"] >= args.max_iterations)
        if done:
            break
    if not args.quiet:
        sys.stderr.write("\n")
    model.load_state_dict(torch.load(out / "best.pt"))
    export(model, out, {"training_seconds": round(state["seconds"], 1), "iterations": state["iterations"],
                        "training_images": int(len(tr)), "best_val_loss": state["best"]})
    print(json.dumps({"iterations": state["iterations"], "epochs": state["epoch"], "seconds": round(state["seconds"], 1),
                      "best_val_loss": state["best"], "history": state["history"]}))


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m dlppf.detect")
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train")
    t.add_argument("--arch", default="compact", choices=["compact"])
    t.add_argument("--data", required=True)
    t.add_argument("--out", required=True)
    t.add_argument("--minutes", type=float, default=10.0)
    t.add_argument("--threads", type=int, default=2)
    t.add_argument("--seed", type=int, default=1)
    t.add_argument("--max-images", type=int, default=None)
    t.add_argument("--max-iterations", type=int, default=None)
    t.add_argument("--resume", action="store_true")
    t.add_argument("--quiet", action="store_true")
    e = sub.add_parser("export")
    e.add_argument("--checkpoint", required=True)
    e.add_argument("--out", required=True)
    args = p.parse_args(argv)
    try:
        if args.command == "train":
            if args.minutes <= 0 or args.threads < 1:
                raise DataError("--minutes must be > 0 and --threads >= 1")
            train(args)
        else:
            model = compact.CompactDetector()
            try:
                saved = torch.load(args.checkpoint)
            except Exception as ex:  # a missing or corrupt checkpoint
                raise DataError(f"{args.checkpoint}: not a dlppf checkpoint ({ex})") from ex
            model.load_state_dict(saved["model"] if "model" in saved else saved)
            export(model, args.out, {})
    except DataError as ex:
        print(f"dlppf.detect: error: {ex}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
