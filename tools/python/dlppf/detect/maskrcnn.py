"""The paper's detector (Section 4.1): torchvision's Mask R-CNN, trained from scratch here (no pretrained
weights can be downloaded), with the paper's settings where they apply:

  - FPN with anchors of aspect ratios 0.5, 1, 2 on 5 levels (sizes 32 .. 512);
  - RPN NMS 0.7, 6000 proposals before NMS, 2000 after it in training and 1000 in testing;
  - 200 ROIs per image sampled at 1 positive : 3 (positive fraction 0.33);
  - detection NMS 0.3, at most 100 detections per image;
  - SGD, momentum 0.9, weight decay 1e-4;
  - the 4-stage schedule of Section 4.1 (5 + 12 + 2 + 1 of 20 epochs) scaled to the time budget: stage 1
    trains the heads and the RPN with the backbone frozen (only when starting from given weights, --init: a
    random backbone cannot be frozen usefully), stages 2-4 train everything at the learning rate x 1, 1/10,
    1/100.

Backbones: resnet101 (the paper's), resnet50, mobilenet_v3 (mobilenet_v3_large FPN: 3 levels). A GPU is
used when torch sees one.

Normalisation: a backbone trained from scratch has trained batch norm (nn.BatchNorm2d), as torchvision's
own builders give one without pretrained weights; torchvision's FrozenBatchNorm2d, the default of its
backbone helpers, is for pretrained weights: with fresh weights it is the identity, and a deep backbone
without normalisation did not learn (version-1 models, which had it: no detection above 0.05 after 60
minutes). A model fine-tuned from --init keeps the normalisation of its weights."""
import json
import pathlib
import time

import numpy as np
import torch
from torch import nn
from torchvision.models.detection import MaskRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.backbone_utils import mobilenet_backbone, resnet_fpn_backbone
from torchvision.ops import FrozenBatchNorm2d, MultiScaleRoIAlign

from .data import NUM_CLASSES, DataError
from .preprocess import detection_record, network_input

FORMAT = "dlppf-maskrcnn-1"
STAGES = [(5, 1.0, True), (12, 1.0, False), (2, 0.1, False), (1, 0.01, False)]  # epochs, lr factor, freeze backbone


NORMS = {"batch": nn.BatchNorm2d, "frozen": FrozenBatchNorm2d}


def build(backbone="resnet101", min_size=480, max_size=640, norm="batch", roi_samples=200, classes=NUM_CLASSES):
    """torchvision's Mask R-CNN with the paper's settings; `norm` is the backbone's normalisation ("batch":
    trained batch norm, for training from scratch; "frozen": fixed statistics, version-1 models);
    `roi_samples` the proposals per image the box and mask heads train on (the paper's 200; training only);
    `classes` the object classes (class k = obj_id k; the paper set with the banana: 10)."""
    if norm not in NORMS:
        raise DataError(f"unknown normalisation {norm!r} (batch or frozen)")
    common = dict(num_classes=classes + 1, min_size=min_size, max_size=max_size,
                  rpn_pre_nms_top_n_train=6000, rpn_pre_nms_top_n_test=6000,
                  rpn_post_nms_top_n_train=2000, rpn_post_nms_top_n_test=1000, rpn_nms_thresh=0.7,
                  box_batch_size_per_image=roi_samples, box_positive_fraction=0.33, box_nms_thresh=0.3,
                  box_detections_per_img=100)
    if backbone in ("resnet101", "resnet50"):
        bb = resnet_fpn_backbone(backbone_name=backbone, weights=None, norm_layer=NORMS[norm], trainable_layers=5)
        anchors = AnchorGenerator(sizes=((32,), (64,), (128,), (256,), (512,)), aspect_ratios=((0.5, 1.0, 2.0),) * 5)
        return MaskRCNN(bb, rpn_anchor_generator=anchors, **common)
    if backbone == "mobilenet_v3":
        bb = mobilenet_backbone(backbone_name="mobilenet_v3_large", weights=None, fpn=True, norm_layer=NORMS[norm],
                                trainable_layers=6)
        anchors = AnchorGenerator(sizes=((32, 64, 128, 256, 512),) * 3, aspect_ratios=((0.5, 1.0, 2.0),) * 3)
        box_pool = MultiScaleRoIAlign(featmap_names=["0", "1", "pool"], output_size=7, sampling_ratio=2)
        mask_pool = MultiScaleRoIAlign(featmap_names=["0", "1", "pool"], output_size=14, sampling_ratio=2)
        return MaskRCNN(bb, rpn_anchor_generator=anchors, box_roi_pool=box_pool, mask_roi_pool=mask_pool, **common)
    raise DataError(f"unknown backbone {backbone!r} (resnet101, resnet50 or mobilenet_v3)")


def targets_of(inst, obj_ids):
    """An instance map (0 background, k + 1 = instance k) -> torchvision's target dict."""
    boxes, labels, masks = [], [], []
    for k, oid in enumerate(obj_ids):
        m = inst == k + 1
        if m.sum() < 16:
            continue
        ys, xs = np.nonzero(m)
        boxes.append([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1])
        labels.append(oid)
        masks.append(m)
    h, w = inst.shape
    return {"boxes": torch.tensor(boxes, dtype=torch.float32).reshape(-1, 4),
            "labels": torch.tensor(labels, dtype=torch.int64),
            "masks": torch.from_numpy(np.stack(masks) if masks else np.zeros((0, h, w), bool)).to(torch.uint8)}


def to_tensor(rgb):
    return torch.from_numpy(rgb).permute(2, 0, 1).float() / 255.0


def train(args, images, maps, ids, out, augment, bar, classes=NUM_CLASSES):
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    ckpt = out / "maskrcnn_checkpoint.pt"
    saved = torch.load(ckpt, map_location=device) if args.resume and ckpt.exists() else None
    init = torch.load(args.init, map_location=device) if args.init and saved is None else None
    # The normalisation: the checkpoint's (before it was recorded: frozen), the --init model's, else trained.
    if saved is not None:
        norm = saved["state"].get("norm", "frozen")
    elif init is not None:
        norm = init["meta"].get("norm", "frozen")
    else:
        norm = "batch"
    model = build(args.backbone, images.shape[1], images.shape[2], norm, args.roi_samples, classes).to(device)
    if init is not None:
        # The heads of a model with other classes (the nine-class models before the banana) start afresh.
        own = model.state_dict()
        model.load_state_dict({k: v for k, v in init["model"].items() if k in own and own[k].shape == v.shape},
                              strict=False)
    params = [p for p in model.parameters() if p.requires_grad]
    lr = args.lr if args.lr else 0.01
    opt = torch.optim.SGD(params, lr=lr, momentum=0.9, weight_decay=1e-4)
    state = {"iterations": 0, "seconds": 0.0, "history": [], "device": str(device), "norm": norm}
    if saved is not None:
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["optimizer"])
        state = saved["state"]
        state["norm"] = norm
        rng = np.random.default_rng(args.seed + state["iterations"])
    budget = args.minutes * 60.0
    start = time.time() - state["seconds"]
    total_epochs = sum(s[0] for s in STAGES)
    batch = 2
    last_save = time.time()

    def stage_at(frac):
        acc = 0.0
        for epochs, factor, freeze in STAGES:
            acc += epochs / total_epochs
            if frac < acc:
                return factor, freeze
        return STAGES[-1][1], STAGES[-1][2]

    while True:
        elapsed = time.time() - start
        if elapsed > budget or (args.max_iterations and state["iterations"] >= args.max_iterations):
            break
        frac = elapsed / budget
        factor, freeze = stage_at(frac)
        freeze = freeze and bool(args.init)
        for name, p in model.backbone.body.named_parameters():
            p.requires_grad_(not freeze)
        # A linear warm-up over the first 200 iterations (from scratch, SGD diverges without it).
        warm = min(1.0, (state["iterations"] + 1) / 200.0)
        for g in opt.param_groups:
            g["lr"] = lr * factor * warm
        sel = rng.choice(len(images), size=batch, replace=False)
        xs, ts = [], []
        for i in sel:
            img, ins = augment(images[i], maps[i], rng)
            t = targets_of(ins, ids[i])
            if len(t["labels"]) == 0:
                continue
            xs.append(to_tensor(img).to(device))
            ts.append({k: v.to(device) for k, v in t.items()})
        if not xs:
            continue
        model.train()
        losses = model(xs, ts)
        loss = sum(losses.values())
        if not torch.isfinite(loss):
            raise DataError(f"maskrcnn: the loss diverged at iteration {state['iterations']} (lower --lr)")
        opt.zero_grad()
        loss.backward()
        opt.step()
        state["iterations"] += 1
        # History: the mean loss over the iterations since the previous entry (one batch's loss is too
        # noisy to show a trend over a few tens of iterations); the window survives a resume.
        window = state.setdefault("loss_window", [0.0, 0])
        window[0] += float(loss.item())
        window[1] += 1
        if state["iterations"] == 1 or state["iterations"] % 10 == 0:
            state["history"].append({"iterations": state["iterations"], "seconds": round(time.time() - start, 1),
                                     "loss": window[0] / window[1]})
            state["loss_window"] = [0.0, 0]
        if not args.quiet:
            bar(time.time() - start, budget, start, f"loss {loss.item():.3f}")
        if time.time() - last_save > 120:
            _save(ckpt, model, opt, state, start)
            last_save = time.time()
    _save(ckpt, model, opt, state, start)
    meta = {"format": FORMAT, "version": 2, "arch": "maskrcnn", "backbone": args.backbone, "norm": norm,
            "classes": list(range(1, classes + 1)), "input_width": int(images.shape[2]),
            "input_height": int(images.shape[1]), "training_seconds": round(state["seconds"], 1),
            "iterations": state["iterations"],
            "device": state["device"] + (f" ({args.threads} threads)" if state["device"] == "cpu" else ""),
            "training_data": str(args.data)}
    tmp = out / "maskrcnn.pt.tmp"
    torch.save({"model": model.state_dict(), "meta": meta}, tmp)
    tmp.replace(out / "maskrcnn.pt")
    tmp = out / "maskrcnn.json.tmp"
    tmp.write_text(json.dumps(meta, indent=1) + "\n")
    tmp.replace(out / "maskrcnn.json")
    return state


def _save(path, model, opt, state, start):
    state["seconds"] = time.time() - start
    tmp = path.with_suffix(".pt.tmp")
    torch.save({"model": model.state_dict(), "optimizer": opt.state_dict(), "state": state}, tmp)
    tmp.replace(path)


class MaskRcnnRunner:
    """MODEL (maskrcnn.pt, or its folder) -> the same detection records as the compact runner."""

    def __init__(self, model, threads=None, min_score=0.05):  # torchvision's box_score_thresh, as COCO scoring wants
        p = pathlib.Path(model)
        if p.is_dir():
            p = p / "maskrcnn.pt"
        try:
            saved = torch.load(p, map_location="cpu")
            self.meta = saved["meta"]
        except (OSError, RuntimeError, KeyError, TypeError) as e:
            raise DataError(f"{p}: not a dlppf Mask R-CNN model ({e})") from e
        if self.meta.get("format") != FORMAT:
            raise DataError(f"{p}: format {self.meta.get('format')!r}, expected {FORMAT!r}")
        if threads:
            torch.set_num_threads(threads)
        self.device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
        self.model = build(self.meta["backbone"], self.meta["input_height"], self.meta["input_width"],
                           self.meta.get("norm", "frozen"), classes=max(self.meta.get("classes") or [NUM_CLASSES]))
        self.model.load_state_dict(saved["model"])
        self.model.to(self.device).eval()
        self.min_score = min_score

    def detect(self, bgr, roi=None):
        t0 = time.time()
        rgb = network_input(bgr, roi, self.meta["input_width"], self.meta["input_height"])
        with torch.no_grad():
            o = self.model([to_tensor(rgb).to(self.device)])[0]
        size = (bgr.shape[1], bgr.shape[0])
        out = []
        for label, score, mask in zip(o["labels"].cpu().numpy(), o["scores"].cpu().numpy(), o["masks"].cpu().numpy()):
            if score >= self.min_score:
                r = detection_record(label, score, mask[0], size, 0.5)
                if r:
                    out.append(r)
        out.sort(key=lambda d: (-d["score"], d["bbox"]))
        return out, time.time() - t0
