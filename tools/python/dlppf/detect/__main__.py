"""python3 -m dlppf.detect train|export|infer|evaluate: the detectors' training, export and evaluation.

  train  --arch compact --data DIR --out MODEL_DIR (--iterations N | --minutes M) [--threads T] [--seed S]
         [--max-images N] [--resume] [--patience E] [--lr LR]
         the compact detector on DIR/train_pbr (dlppf simulate detector-train), validated on a held-out tenth
         of it every epoch (early stopping after --patience epochs without a better validation loss); keeps
         MODEL_DIR/checkpoint.pt (resumable) and writes MODEL_DIR/compact.onnx + compact.json + best.pt.
         --iterations: a budget in optimiser steps (the learning-rate schedule runs over them), with torch's
         deterministic algorithms on T threads, so the same command gives the same weights on any machine
         of the same CPU family; --minutes: a wall-clock budget (what the machine and its load allow).
  train  --arch maskrcnn --data DIR --out MODEL_DIR [--backbone resnet101|resnet50|mobilenet_v3]
         [--minutes M] [--init WEIGHTS] [--resume] ...
         the paper's torchvision Mask R-CNN (maskrcnn.py: its settings and schedule); writes
         MODEL_DIR/maskrcnn.pt + maskrcnn.json, checkpoints MODEL_DIR/maskrcnn_checkpoint.pt every 2 min.
  export --checkpoint FILE --out MODEL_DIR   the compact ONNX model and its sidecar from a checkpoint.
  infer  --model MODEL --dataset DIR --split S --out detections.json   a compact model folder or a Mask R-CNN
         (maskrcnn.pt or its folder) in torch, BOP detections JSON (the compact decoder is the C++ one's).
  evaluate --detections FILE --dataset DIR --split S [--out REPORT.json]   COCO-style bbox and segm AP
         (visible boxes and masks), AP50, AP75, recall@0.5, class accuracy of the matched, ms per image.
  compare --entry NAME=REPORT.json,MODEL_FILE ... --out TABLE.md   the detectors side by side.
"""
import argparse
import json
import pathlib
import sys
import time

import cv2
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


def _gt(dataset, split):
    """{(scene, im, obj): [(box, mask)]} from scene_gt_info (bbox_visib) and mask_visib."""
    root = pathlib.Path(dataset) / split
    if not root.is_dir():
        raise DataError(f"{root}: no such split")
    out = {}
    for scene in sorted(p for p in root.iterdir() if p.is_dir()):
        gt = json.loads((scene / "scene_gt.json").read_text())
        info = json.loads((scene / "scene_gt_info.json").read_text())
        for im in gt:
            for k, g in enumerate(gt[im]):
                box = info[im][k]["bbox_visib"]
                if box[2] <= 0 or box[3] <= 0:
                    continue
                m = cv2.imread(str(scene / "mask_visib" / f"{int(im):06d}_{k:06d}.png"), cv2.IMREAD_GRAYSCALE)
                if m is None:
                    raise DataError(f"{scene}: missing mask_visib for {im}/{k}")
                out.setdefault((int(scene.name), int(im), int(g["obj_id"])), []).append((box, m > 0))
    return out


def evaluate(args):
    from . import coco_eval
    try:
        dets_json = json.loads(pathlib.Path(args.detections).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise DataError(f"{args.detections}: cannot read detections ({e})") from e
    gt = _gt(args.dataset, args.split)
    gts_box = {(k[0], k[1], k[2]): [b for b, _ in v] for k, v in gt.items()}
    gts_mask = {(k[0], k[1], k[2]): [m for _, m in v] for k, v in gt.items()}
    det_box, det_mask, times = {}, {}, {}
    for i, d in enumerate(dets_json):
        try:
            key = (int(d["scene_id"]), int(d["image_id"]), int(d["category_id"]))
            det_box.setdefault(key, []).append((float(d["score"]), d["bbox"]))
            if "segmentation" in d:
                det_mask.setdefault(key, []).append((float(d["score"]), coco_eval.rle_decode(d["segmentation"])))
            times[key[:2]] = float(d.get("time", -1))
        except (KeyError, TypeError, ValueError) as e:
            raise DataError(f"{args.detections}: detection {i} malformed ({e})") from e
    # Keys (image, class) with the image packed as (scene, im).
    pack = lambda d: {((k[0], k[1]), k[2]): v for k, v in d.items()}
    ap, ap50, ap75, rec = coco_eval.average_precision(pack(gts_box), pack(det_box), coco_eval.box_iou)
    sap, sap50, _, _ = coco_eval.average_precision(pack(gts_mask), pack(det_mask), coco_eval.mask_iou)
    # Class accuracy of the detections that find an object: per detection and of the best one per object.
    class_all, class_top1 = coco_eval.class_accuracy(pack(gts_box), pack(det_box))
    report = {"bbox_ap": ap, "bbox_ap50": ap50, "bbox_ap75": ap75, "recall50": rec, "segm_ap": sap, "segm_ap50": sap50,
              "class_accuracy": class_all, "class_accuracy_top1": class_top1, "images": len({k[:2] for k in gts_box}),
              "ms_per_image": 1000 * float(np.mean([t for t in times.values() if t >= 0])) if times else 0.0}
    text = json.dumps(report, indent=1)
    if args.out:
        tmp = pathlib.Path(args.out + ".tmp")
        tmp.write_text(text + "\n")
        tmp.replace(args.out)
    print(text)


def infer(args):
    from . import coco_eval
    from .runner import load_runner
    model = pathlib.Path(args.model)
    arch = "maskrcnn" if model.suffix == ".pt" or (model / "maskrcnn.pt").exists() else "compact"
    runner = load_runner(arch, model)
    root = pathlib.Path(args.dataset) / args.split
    if not root.is_dir():
        raise DataError(f"{root}: no such split")
    if args.max_images is not None and args.max_images < 1:
        raise DataError(f"--max-images must be >= 1, got {args.max_images}")
    out = []
    done = 0
    for scene in sorted(p for p in root.iterdir() if p.is_dir()):
        if args.max_images is not None and done >= args.max_images:
            break
        try:
            cams = json.loads((scene / "scene_camera.json").read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise DataError(f"{scene / 'scene_camera.json'}: cannot read ({e})") from e
        for im in sorted(cams, key=int):
            if args.max_images is not None and done >= args.max_images:
                break
            done += 1
            bgr = cv2.imread(str(scene / "rgb" / f"{int(im):06d}.png"), cv2.IMREAD_COLOR)
            if bgr is None:
                raise DataError(f"{scene}: cannot read image {im}")
            dets, seconds = runner.detect(bgr)
            for d in dets:
                out.append({"scene_id": int(scene.name), "image_id": int(im), "category_id": d["category_id"],
                            "score": d["score"], "bbox": d["bbox"], "segmentation": coco_eval.rle_encode(d["mask"]),
                            "time": seconds})
    tmp = pathlib.Path(args.out + ".tmp")
    tmp.write_text(json.dumps(out))
    tmp.replace(args.out)
    print(f"wrote {len(out)} detections ({arch}) to {args.out}")


def train_maskrcnn(args):
    from . import maskrcnn
    torch.set_num_threads(args.threads)
    images, maps, ids, _ = load_split(args.data, "train_pbr", args.input_size or INPUT_SIZE, args.max_images)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    state = maskrcnn.train(args, images, maps, ids, out, augment, _bar)
    if not args.quiet:
        sys.stderr.write("\n")
    print(json.dumps({"iterations": state["iterations"], "seconds": round(state["seconds"], 1), "device": state["device"],
                      "history": state["history"]}))


def compare(args):
    """Evaluation reports of several detectors -> one Markdown table (the issue's comparison)."""
    lines = [f"# 2D detectors on the held-out split ({args.split_name})", "",
             *(f"{c}" for c in args.note), "",
             "| detector | training min | device | bbox AP50 | bbox AP | segm AP50 | recall@0.5 | class accuracy | class accuracy, top-1 | ms per image | model MB |",
             "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for entry in args.entry:
        name, _, files = entry.partition("=")
        report_path, _, model = files.partition(",")
        if not (name and report_path and model):
            raise DataError(f"--entry {entry!r}: expected NAME=REPORT.json,MODEL_FILE")
        try:
            r = json.loads(pathlib.Path(report_path).read_text())
            model = pathlib.Path(model)
            sidecar = json.loads(model.with_suffix(".json").read_text())
            mb = model.stat().st_size / 1e6
        except (OSError, json.JSONDecodeError) as e:
            raise DataError(f"--entry {name}: {e}") from e
        try:
            top1 = f"{r['class_accuracy_top1']:.3f}" if "class_accuracy_top1" in r else "- (older report)"
            ms = f"{r['ms_per_image']:.0f}" if r["ms_per_image"] > 0 else "- (no detections)"
            lines.append(f"| {name} | {sidecar.get('training_seconds', 0) / 60:.1f} | "
                         f"{sidecar.get('device', 'cpu (2 threads)')} | {r['bbox_ap50']:.3f} | {r['bbox_ap']:.3f} | "
                         f"{r['segm_ap50']:.3f} | {r['recall50']:.3f} | {r['class_accuracy']:.3f} | {top1} | {ms} | "
                         f"{mb:.1f} |")
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise DataError(f"--entry {name}: {report_path} is not a `dlppf.detect evaluate` report ({e!r})") from e
    lines += ["", "Class accuracy: of the detections that overlap an object by IoU >= 0.5, the fraction with that "
              "object's class (each low-scored alternative class counts). Top-1: of the objects found, the fraction "
              "whose highest-scored overlapping detection has the right class (the class a user keeping the best "
              "detection per object gets)."]
    text = "\n".join(lines) + "\n"
    tmp = pathlib.Path(args.out + ".tmp")
    tmp.write_text(text)
    tmp.replace(args.out)
    print(text)


def _input_size(text):
    """'WxH' -> (W, H), each 64..2048."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected WxH, e.g. 160x120") from None
    if not (64 <= w <= 2048 and 64 <= h <= 2048):
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be 64..2048")
    return w, h


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m dlppf.detect")
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train")
    t.add_argument("--arch", default="compact", choices=["compact", "maskrcnn"])
    t.add_argument("--data", required=True)
    t.add_argument("--out", required=True)
    t.add_argument("--minutes", type=float, default=None,
                   help="a wall-clock budget (default 10 when --iterations is not given; maskrcnn: always minutes)")
    t.add_argument("--iterations", type=int, default=None,
                   help="compact: a budget in iterations, deterministic (the learning-rate schedule runs over it)")
    t.add_argument("--threads", type=int, default=2)
    t.add_argument("--seed", type=int, default=1)
    t.add_argument("--max-images", type=int, default=None)
    t.add_argument("--max-iterations", type=int, default=None)
    t.add_argument("--resume", action="store_true")
    t.add_argument("--lr", type=float, default=None,
                   help="initial learning rate: compact (Adam, cosine decay to 2 %%) 3e-3; maskrcnn (SGD) 0.01")
    t.add_argument("--backbone", default="resnet101", choices=["resnet101", "resnet50", "mobilenet_v3"])
    t.add_argument("--init", default=None, help="maskrcnn: start from these weights (a maskrcnn.pt)")
    t.add_argument("--roi-samples", type=int, default=200,
                   help="maskrcnn: proposals per image the box and mask heads train on (the paper's 200)")
    t.add_argument("--input-size", type=_input_size, default=None,
                   help="maskrcnn: the network's input WxH (default 640x480; the images are resized to it, and "
                        "inference resizes to the size the model was trained at)")
    t.add_argument("--patience", type=int, default=3, help="epochs without a better validation loss before stopping")
    t.add_argument("--quiet", action="store_true")
    e = sub.add_parser("export")
    e.add_argument("--checkpoint", required=True)
    e.add_argument("--out", required=True)
    i = sub.add_parser("infer")
    i.add_argument("--model", required=True)
    i.add_argument("--dataset", required=True)
    i.add_argument("--split", required=True)
    i.add_argument("--out", required=True)
    i.add_argument("--max-images", type=int, default=None, help="only the first N images (in scene, image order)")
    v = sub.add_parser("evaluate")
    v.add_argument("--detections", required=True)
    v.add_argument("--dataset", required=True)
    v.add_argument("--split", required=True)
    v.add_argument("--out", default=None)
    c = sub.add_parser("compare")
    c.add_argument("--entry", action="append", required=True, help="NAME=EVALUATE_REPORT.json,MODEL_FILE (repeatable)")
    c.add_argument("--split-name", default="test_top")
    c.add_argument("--note", action="append", default=[], help="a line of text under the title (repeatable)")
    c.add_argument("--out", required=True)
    args = p.parse_args(argv)
    try:
        if args.command == "compare":
            compare(args)
        elif args.command == "evaluate":
            evaluate(args)
        elif args.command == "infer":
            infer(args)
        elif args.command == "train":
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
        else:
            try:
                saved = torch.load(args.checkpoint)
                weights = saved["model"] if "model" in saved else saved
                model = compact.CompactDetector(num_classes=compact.classes_of(weights))
            except Exception as ex:  # a missing or corrupt checkpoint
                raise DataError(f"{args.checkpoint}: not a dlppf checkpoint ({ex})") from ex
            model.load_state_dict(weights)
            export(model, args.out, {})
    except DataError as ex:
        print(f"dlppf.detect: error: {ex}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
