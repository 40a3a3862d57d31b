"""Scoring detections on a BOP split (COCO-style bbox and segm AP of the visible boxes and masks, class
accuracy, time per image) and the detectors side by side; `python3 -m dlppf.detect evaluate|compare`."""
import json
import pathlib

import cv2
import numpy as np

from . import coco_eval
from .data import DataError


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


def per_class(gts_box, det_box):
    """{obj_id: bbox AP, AP50, recall@0.5 and the GT instances} of each class with GT (the same COCO rule,
    one class at a time): e.g. the banana's AP50 on Table 6's piles."""
    out = {}
    for c in sorted({k[2] for k in gts_box}):
        g = {((k[0], k[1]), k[2]): v for k, v in gts_box.items() if k[2] == c}
        d = {((k[0], k[1]), k[2]): v for k, v in det_box.items() if k[2] == c}
        ap, ap50, _, rec = coco_eval.average_precision(g, d, coco_eval.box_iou)
        out[str(c)] = {"bbox_ap": ap, "bbox_ap50": ap50, "recall50": rec, "instances": sum(len(v) for v in g.values())}
    return out


def evaluate(args):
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
              "ms_per_image": 1000 * float(np.mean([t for t in times.values() if t >= 0])) if times else 0.0,
              "per_class": per_class(gts_box, det_box)}
    text = json.dumps(report, indent=1)
    if args.out:
        tmp = pathlib.Path(args.out + ".tmp")
        tmp.write_text(text + "\n")
        tmp.replace(args.out)
    print(text)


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


def per_class_report(args):
    """An evaluation report's classes -> a Markdown table (`python3 -m dlppf.detect per-class`): bbox AP50,
    AP and recall@0.5 of each class, names from the dataset's objects.json (the catalogue export)."""
    try:
        r = json.loads(pathlib.Path(args.evaluation).read_text())
        classes = r["per_class"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise DataError(f"{args.evaluation}: not a `dlppf.detect evaluate` report with per_class ({e!r})") from e
    names = {}
    objects = pathlib.Path(args.dataset) / "objects.json"
    if objects.exists():
        try:
            names = {int(o["obj_id"]): o["name"] for o in json.loads(objects.read_text())["objects"]}
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
            raise DataError(f"{objects}: expected {{'objects': [{{'obj_id', 'name'}}, ...]}} ({e!r})") from e
    lines = [f"# {args.title}", "", *args.note, "",
             "| object | obj_id | GT instances | bbox AP50 | bbox AP | recall@0.5 |", "|---|---:|---:|---:|---:|---:|"]
    try:
        for c, v in sorted(classes.items(), key=lambda kv: int(kv[0])):
            lines.append(f"| {names.get(int(c), 'obj_%06d' % int(c))} | {int(c)} | {v['instances']} | {v['bbox_ap50']:.3f} | "
                         f"{v['bbox_ap']:.3f} | {v['recall50']:.3f} |")
        lines.append(f"| all (mean over the classes) | | | {r['bbox_ap50']:.3f} | {r['bbox_ap']:.3f} | {r['recall50']:.3f} |")
    except (KeyError, TypeError, ValueError) as e:
        raise DataError(f"{args.evaluation}: malformed per_class entry ({e!r})") from e
    text = "\n".join(lines) + "\n"
    tmp = pathlib.Path(args.out + ".tmp")
    tmp.write_text(text)
    tmp.replace(args.out)
    print(text)
