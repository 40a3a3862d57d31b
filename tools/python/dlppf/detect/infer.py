"""Running a trained detector: the compact model in torch (the same decoder as the C++ one) or a Mask R-CNN
checkpoint, on one image (load_runner) or on every image of a BOP split (`python3 -m dlppf.detect infer`).
Both give the same detection records (BOP 2D detections without ids)."""
import json
import pathlib
import time

import cv2
import numpy as np
import torch

from . import coco_eval, compact
from .data import DataError
from .preprocess import detection_record, network_input


class CompactRunner:
    """MODEL_DIR/best.pt + compact.json (dlppf.detect train --arch compact)."""

    def __init__(self, model_dir, threads=None, peak_radius=2, max_vote=8.0):
        model_dir = pathlib.Path(model_dir)
        try:
            self.meta = json.loads((model_dir / "compact.json").read_text())
            state = torch.load(model_dir / "best.pt")
        except (OSError, json.JSONDecodeError, RuntimeError) as e:
            raise DataError(f"{model_dir}: not a compact model directory ({e})") from e
        if self.meta.get("format") != "dlppf-detector-1":
            raise DataError(f"{model_dir / 'compact.json'}: format {self.meta.get('format')!r}, expected 'dlppf-detector-1'")
        if threads:
            torch.set_num_threads(threads)
        try:
            self.model = compact.CompactDetector(num_classes=compact.classes_of(state))
        except KeyError as e:
            raise DataError(f"{model_dir / 'best.pt'}: not compact detector weights ({e})") from e
        self.model.load_state_dict(state)
        self.model.eval()
        self.peak_radius = peak_radius
        self.max_vote = max_vote

    def detect(self, bgr, roi=None):
        """BGR uint8 image -> [{category_id, score, bbox [x, y, w, h], mask (H x W bool)}], best first, and
        the seconds it took. `roi` = (x, y, w, h): the paper's preprocessing, pixels outside set to zero."""
        t0 = time.time()
        rgb = network_input(bgr, roi, self.meta["input_width"], self.meta["input_height"])
        with torch.no_grad():
            sem, cen, off = self.model(compact.normalise(rgb[None]))
        dets = compact.decode(sem[0].numpy(), cen[0].numpy(), off[0].numpy(), self.meta["center_threshold"],
                              peak_radius=self.peak_radius, max_vote=self.max_vote)
        size = (bgr.shape[1], bgr.shape[0])
        out = [r for r in (detection_record(c, sc, m.astype(np.uint8) * 255, size, 127) for c, sc, m in dets) if r]
        out.sort(key=lambda d: (-d["score"], d["bbox"]))
        return out, time.time() - t0


def load_runner(arch, model, threads=None):
    if arch == "compact":
        return CompactRunner(model, threads)
    if arch == "maskrcnn":
        from . import maskrcnn
        return maskrcnn.MaskRcnnRunner(model, threads)
    raise DataError(f"unknown detector architecture {arch!r} (compact or maskrcnn)")


def infer(args):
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
