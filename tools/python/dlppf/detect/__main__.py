"""python3 -m dlppf.detect train|export ...: the compact detector's training and ONNX export.

  train  --data DIR --out MODEL_DIR [--minutes M] [--threads T] [--seed S] [--max-images N] [--resume]
         trains on DIR/train_pbr (dlppf simulate detector-train), validates on a held-out tenth of it
         every epoch (early stopping when the validation loss has not improved for --patience epochs), keeps
         MODEL_DIR/checkpoint.pt (resumable) and writes MODEL_DIR/compact.onnx + compact.json.
  export --checkpoint FILE --out MODEL_DIR   the ONNX model and its sidecar from a checkpoint.
  infer  --model MODEL_DIR --dataset DIR --split S --out detections.json   the compact model in torch
         (the same decoder as the C++ one), BOP detections JSON.
  evaluate --detections FILE --dataset DIR --split S [--out REPORT.json]   COCO-style bbox and segm AP
         (visible boxes and masks), AP50, AP75, recall@0.5, class accuracy of the matched, ms per image.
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
from .data import FORMAT_VERSION, NUM_CLASSES, DataError, augment, load_split

INPUT_SIZE = (640, 480)  # width, height of the network input (the top view, resized; objects are small in it)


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
        done = state["seconds"] > budget or state["stale"] >= args.patience or (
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
    # Class accuracy: detections whose box overlaps some GT box by >= 0.5, the right class or not.
    right = total = 0
    by_image = {}
    for (s, im, c), boxes in gts_box.items():
        for b in boxes:
            by_image.setdefault((s, im), []).append((c, b))
    for (s, im, c), ds in det_box.items():
        for _, b in ds:
            best = max(((coco_eval.box_iou(b, g), gc) for gc, g in by_image.get((s, im), [])), default=(0, None))
            if best[0] >= 0.5:
                total += 1
                right += best[1] == c
    report = {"bbox_ap": ap, "bbox_ap50": ap50, "bbox_ap75": ap75, "recall50": rec, "segm_ap": sap, "segm_ap50": sap50,
              "class_accuracy": right / total if total else 0.0, "images": len({k[:2] for k in gts_box}),
              "ms_per_image": 1000 * float(np.mean([t for t in times.values() if t >= 0])) if times else 0.0}
    text = json.dumps(report, indent=1)
    if args.out:
        tmp = pathlib.Path(args.out + ".tmp")
        tmp.write_text(text + "\n")
        tmp.replace(args.out)
    print(text)


def infer(args):
    model_dir = pathlib.Path(args.model)
    try:
        meta = json.loads((model_dir / "compact.json").read_text())
        state = torch.load(model_dir / "best.pt")
    except (OSError, json.JSONDecodeError, RuntimeError) as e:
        raise DataError(f"{model_dir}: not a compact model directory ({e})") from e
    model = compact.CompactDetector()
    model.load_state_dict(state)
    model.eval()
    from . import coco_eval
    root = pathlib.Path(args.dataset) / args.split
    out = []
    for scene in sorted(p for p in root.iterdir() if p.is_dir()):
        cams = json.loads((scene / "scene_camera.json").read_text())
        for im in sorted(cams, key=int):
            bgr = cv2.imread(str(scene / "rgb" / f"{int(im):06d}.png"), cv2.IMREAD_COLOR)
            if bgr is None:
                raise DataError(f"{scene}: cannot read image {im}")
            h, w = bgr.shape[:2]
            t0 = time.time()
            rgb = cv2.resize(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), (meta["input_width"], meta["input_height"]),
                             interpolation=cv2.INTER_AREA)
            with torch.no_grad():
                sem, cen, off = model(compact.normalise(rgb[None]))
            dets = compact.decode(sem[0].numpy(), cen[0].numpy(), off[0].numpy(), meta["center_threshold"])
            elapsed = time.time() - t0
            for cls, score, mask in dets:
                full = cv2.resize(mask.astype(np.uint8) * 255, (w, h), interpolation=cv2.INTER_LINEAR) > 127
                ys, xs = np.nonzero(full)
                if len(xs) == 0:
                    continue
                bbox = [float(xs.min()), float(ys.min()), float(xs.max() - xs.min() + 1), float(ys.max() - ys.min() + 1)]
                out.append({"scene_id": int(scene.name), "image_id": int(im), "category_id": cls, "score": score,
                            "bbox": bbox, "segmentation": coco_eval.rle_encode(full), "time": elapsed})
    tmp = pathlib.Path(args.out + ".tmp")
    tmp.write_text(json.dumps(out))
    tmp.replace(args.out)
    print(f"wrote {len(out)} detections to {args.out}")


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
    v = sub.add_parser("evaluate")
    v.add_argument("--detections", required=True)
    v.add_argument("--dataset", required=True)
    v.add_argument("--split", required=True)
    v.add_argument("--out", default=None)
    args = p.parse_args(argv)
    try:
        if args.command == "evaluate":
            evaluate(args)
        elif args.command == "infer":
            infer(args)
        elif args.command == "train":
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
