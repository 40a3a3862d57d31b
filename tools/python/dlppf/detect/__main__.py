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
  per-class --evaluation REPORT.json --dataset DIR --title T [--note LINE ...] --out TABLE.md   an evaluate
         report's classes (AP50, AP, recall@0.5 per object), named from DIR/objects.json.
"""
import argparse
import sys

from . import evaluate, infer, train
from .data import DataError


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
    k = sub.add_parser("per-class")
    k.add_argument("--evaluation", required=True)
    k.add_argument("--dataset", required=True)
    k.add_argument("--title", required=True)
    k.add_argument("--note", action="append", default=[], help="a line of text under the title (repeatable)")
    k.add_argument("--out", required=True)
    args = p.parse_args(argv)
    try:
        if args.command == "per-class":
            evaluate.per_class_report(args)
        elif args.command == "compare":
            evaluate.compare(args)
        elif args.command == "evaluate":
            evaluate.evaluate(args)
        elif args.command == "infer":
            infer.infer(args)
        elif args.command == "train":
            train.run(args)
        else:
            train.export_checkpoint(args.checkpoint, args.out)
    except DataError as ex:
        print(f"dlppf.detect: error: {ex}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
