"""Training the detectors: the compact CNN (an iteration or minute budget, ONNX export) and the paper's
torchvision Mask R-CNN (maskrcnn.py's settings and schedule); `python3 -m dlppf.detect train|export`."""
import json
import pathlib
import sys
import time

import numpy as np
import torch

from . import compact
from .data import FORMAT_VERSION, DataError, augment, load_split, num_classes

INPUT_SIZE = (640, 480)  # width, height of the network input (the top view, resized; objects are small in it)
CROP = (320, 256)  # training crops (multiples of 32, the coarsest level): the network is fully convolutional, a crop keeps the objects' scale at a
                   # quarter of the cost of a whole image, so four times the iterations in the same minutes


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
               "classes": list(range(1, model.sem.out_channels)), "input_width": INPUT_SIZE[0],
               "input_height": INPUT_SIZE[1], "stride": compact.STRIDE, "mean": compact.MEAN, "std": compact.STD,
               "center_threshold": 0.3, **meta}
    tmp = out / "compact.json.tmp"
    tmp.write_text(json.dumps(sidecar, indent=1) + "\n")
    tmp.replace(out / "compact.json")


def _crop(image, inst, rng):
    """A random CROP of an augmented image and its instance map."""
    h, w = inst.shape
    x0 = int(rng.integers(0, w - CROP[0] + 1))
    y0 = int(rng.integers(0, h - CROP[1] + 1))
    return image[y0:y0 + CROP[1], x0:x0 + CROP[0]], inst[y0:y0 + CROP[1], x0:x0 + CROP[0]]


def _spent(state, elapsed, total, budget, max_iterations):
    """Whether the training budget is used up: `total` iterations when set (the wall clock plays no part),
    else `budget` seconds; --max-iterations caps either."""
    if max_iterations and state["iterations"] >= max_iterations:
        return True
    return state["iterations"] >= total if total else elapsed > budget


def train(args):
    torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    classes = num_classes(args.data)
    images, maps, ids, _ = load_split(args.data, "train_pbr", INPUT_SIZE, args.max_images, classes)
    n = len(images)
    n_val = max(1, n // 10)
    order = rng.permutation(n)
    val, tr = order[:n_val], order[n_val:]
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model = compact.CompactDetector(num_classes=classes)
    opt = torch.optim.Adam(model.parameters(), lr=args.lr)  # --lr default for compact: 3e-3
    state = {"epoch": 0, "iterations": 0, "seconds": 0.0, "best": float("inf"), "stale": 0, "history": []}
    ckpt = out / "checkpoint.pt"
    if args.resume and ckpt.exists():
        saved = torch.load(ckpt)
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["optimizer"])
        state = saved["state"]
        rng = np.random.default_rng(args.seed + state["iterations"])
    total = args.iterations  # None: the wall-clock budget of --minutes
    budget = args.minutes * 60.0 if args.minutes else float("inf")
    start = time.time() - state["seconds"]
    batch = min(16, len(tr))  # (a tiny training set: every image in one batch)
    val_x = compact.normalise(images[val])
    val_t = compact.targets(maps[val], [ids[i] for i in val])
    while True:
        model.train()
        perm = rng.permutation(tr)
        for b in range(0, len(perm) - batch + 1, batch):
            sel = perm[b:b + batch]
            # Cosine learning-rate decay over the budget (iterations, or minutes; not epochs).
            frac = state["iterations"] / total if total else min(1.0, (time.time() - start) / budget)
            for g in opt.param_groups:
                g["lr"] = args.lr * (0.02 + 0.98 * 0.5 * (1 + np.cos(np.pi * frac)))
            aug = [_crop(*augment(images[i], maps[i], rng), rng) for i in sel]
            x = compact.normalise(np.stack([a[0] for a in aug]))
            t = compact.targets(np.stack([a[1] for a in aug]), [ids[i] for i in sel])
            loss, parts = compact.loss(model(x), t)
            opt.zero_grad()
            loss.backward()
            opt.step()
            state["iterations"] += 1
            elapsed = time.time() - start
            if not args.quiet:
                if total:
                    _bar(state["iterations"], total, start, f"loss {loss.item():.3f}")
                else:
                    _bar(elapsed, budget, start, f"loss {loss.item():.3f}")
            if _spent(state, elapsed, total, budget, args.max_iterations):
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
        if _spent(state, state["seconds"], total, budget, args.max_iterations) or state["stale"] >= args.patience:
            break
    if not args.quiet:
        sys.stderr.write("\n")
    model.load_state_dict(torch.load(out / "best.pt"))
    export(model, out, {"training_seconds": round(state["seconds"], 1), "iterations": state["iterations"],
                        "iteration_budget": total, "threads": args.threads,
                        "training_images": int(len(tr)), "best_val_loss": state["best"]})
    print(json.dumps({"iterations": state["iterations"], "epochs": state["epoch"], "seconds": round(state["seconds"], 1),
                      "best_val_loss": state["best"], "history": state["history"]}))


def train_maskrcnn(args):
    from . import maskrcnn
    torch.set_num_threads(args.threads)
    classes = num_classes(args.data)
    images, maps, ids, _ = load_split(args.data, "train_pbr", args.input_size or INPUT_SIZE, args.max_images, classes)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    state = maskrcnn.train(args, images, maps, ids, out, augment, _bar, classes)
    if not args.quiet:
        sys.stderr.write("\n")
    print(json.dumps({"iterations": state["iterations"], "seconds": round(state["seconds"], 1), "device": state["device"],
                      "history": state["history"]}))


def export_checkpoint(checkpoint, out_dir):
    """The compact ONNX model and its sidecar from a checkpoint (checkpoint.pt or best.pt)."""
    try:
        saved = torch.load(checkpoint)
        weights = saved["model"] if "model" in saved else saved
        model = compact.CompactDetector(num_classes=compact.classes_of(weights))
    except Exception as ex:  # a missing or corrupt checkpoint
        raise DataError(f"{checkpoint}: not a dlppf checkpoint ({ex})") from ex
    model.load_state_dict(weights)
    export(model, out_dir, {})


def run(args):
    """`train`'s options checked, then the architecture's training."""
    if args.iterations is not None and args.arch != "compact":
        raise DataError("--iterations is for --arch compact (maskrcnn trains for --minutes)")
    if args.iterations is not None and args.minutes is not None:
        raise DataError("--iterations and --minutes: give one budget, not both")
    if args.iterations is not None and args.iterations < 1:
        raise DataError("--iterations must be >= 1")
    if args.iterations is None and args.minutes is None:
        args.minutes = 10.0
    if args.minutes is not None and args.minutes <= 0 or args.threads < 1:
        raise DataError("--minutes must be > 0 and --threads >= 1")
    if not 8 <= args.roi_samples <= 2000:
        raise DataError("--roi-samples must be in [8, 2000]")
    if args.input_size is not None and args.arch != "maskrcnn":
        raise DataError("--input-size is for --arch maskrcnn (the compact network's input is fixed)")
    if args.arch == "maskrcnn":
        train_maskrcnn(args)
    else:
        if args.lr is None:
            args.lr = 3e-3
        train(args)
