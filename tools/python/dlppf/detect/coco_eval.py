"""COCO-style detection AP (Debian 12 has no pycocotools): 101-point interpolated precision, IoU
thresholds 0.50:0.05:0.95, greedy matching by descending score per image and class, maxDets 100 —
the rules of pycocotools' COCOeval (crowd annotations and area ranges left out)."""
import numpy as np

IOU_THRESHOLDS = np.linspace(0.5, 0.95, 10)
RECALL_POINTS = np.linspace(0.0, 1.0, 101)


def rle_decode(rle):
    """COCO uncompressed RLE (column-major, starting with zeros) -> bool mask H x W."""
    h, w = rle["size"]
    flat = np.zeros(h * w, bool)
    pos, val = 0, False
    for c in rle["counts"]:
        flat[pos:pos + c] = val
        pos += c
        val = not val
    if pos != h * w:
        raise ValueError(f"RLE counts sum to {pos}, expected {h * w}")
    return flat.reshape(w, h).T


def rle_encode(mask):
    """bool mask H x W -> COCO uncompressed RLE."""
    flat = np.asarray(mask, bool).T.reshape(-1)
    # Runs between the positions where the value changes, in column-major order; the first run counts
    # background pixels, so a mask whose first pixel is set starts with a run of 0.
    bounds = np.concatenate(([0], np.flatnonzero(flat[1:] != flat[:-1]) + 1, [flat.size]))
    counts = np.diff(bounds).tolist()
    if flat.size and flat[0]:
        counts.insert(0, 0)
    return {"counts": counts, "size": [int(mask.shape[0]), int(mask.shape[1])]}


def box_iou(a, b):
    """[x, y, w, h] boxes."""
    ax1, ay1, bx1, by1 = a[0] + a[2], a[1] + a[3], b[0] + b[2], b[1] + b[3]
    iw = max(0.0, min(ax1, bx1) - max(a[0], b[0]))
    ih = max(0.0, min(ay1, by1) - max(a[1], b[1]))
    inter = iw * ih
    union = a[2] * a[3] + b[2] * b[3] - inter
    return inter / union if union > 0 else 0.0


def mask_iou(a, b):
    inter = np.logical_and(a, b).sum()
    union = np.logical_or(a, b).sum()
    return inter / union if union else 0.0


def average_precision(gts, dets, iou_fn, max_dets=100):
    """gts: {(image, class): [gt, ...]}, dets: {(image, class): [(score, det), ...]}. Returns
    (AP over IoU 0.5:0.95, AP50, AP75, recall at IoU 0.5) averaged over the classes that have GT."""
    classes = sorted({k[1] for k in gts})
    ap = np.zeros((len(IOU_THRESHOLDS), len(classes)))
    recall50 = []
    for ci, c in enumerate(classes):
        keys = {k for k in list(gts) + list(dets) if k[1] == c}
        n_gt = sum(len(gts.get(k, [])) for k in keys)
        for ti, th in enumerate(IOU_THRESHOLDS):
            scored = []  # (score, is_true_positive)
            for k in keys:
                g = gts.get(k, [])
                ds = sorted(dets.get(k, []), key=lambda sd: -sd[0])[:max_dets]
                used = [False] * len(g)
                for s, d in ds:
                    best, best_j = th, -1
                    for j, gg in enumerate(g):
                        if used[j]:
                            continue
                        iou = iou_fn(d, gg)
                        if iou >= best:
                            best, best_j = iou, j
                    if best_j >= 0:
                        used[best_j] = True
                    scored.append((s, best_j >= 0))
            scored.sort(key=lambda x: -x[0])
            tp = np.cumsum([t for _, t in scored]) if scored else np.zeros(0)
            fp = np.cumsum([not t for _, t in scored]) if scored else np.zeros(0)
            rec = tp / max(1, n_gt)
            prec = tp / np.maximum(1, tp + fp)
            # Precision made monotone, sampled at 101 recall points (COCOeval).
            for i in range(len(prec) - 2, -1, -1):
                prec[i] = max(prec[i], prec[i + 1])
            q = np.zeros(len(RECALL_POINTS))
            idx = np.searchsorted(rec, RECALL_POINTS, side="left")
            for ri, pi in enumerate(idx):
                if pi < len(prec):
                    q[ri] = prec[pi]
            ap[ti, ci] = q.mean()
            if ti == 0:
                recall50.append(rec[-1] if len(rec) else 0.0)
    return float(ap.mean()), float(ap[0].mean()), float(ap[5].mean()), float(np.mean(recall50))


def class_accuracy(gts, dets, iou=0.5):
    """Class accuracy of the detections that localise an object, two ways.

    gts: {(image, class): [box]}, dets: {(image, class): [(score, box)]}, boxes [x, y, w, h].
    - per detection: of all detections whose box overlaps some ground-truth box by >= iou, the fraction
      whose class is that of the best-overlapping one. A detector that also emits low-scored alternative
      classes for one object (Mask R-CNN's per-class boxes) is charged for each of them.
    - top-1: of the ground-truth objects that some detection overlaps by >= iou, the fraction for which
      the highest-scored such detection has the right class: the class a user who keeps the best detection
      per object gets (a score threshold does much the same).
    Returns (per_detection, top1); 0.0 where nothing is matched."""
    by_image = {}
    for (im, c), boxes in gts.items():
        for b in boxes:
            by_image.setdefault(im, []).append((c, b))
    right = total = 0
    best_per_gt = {}  # (image, index of the GT in by_image[image]) -> (score, detected class)
    for (im, c), ds in dets.items():
        objects = by_image.get(im, [])
        for score, b in ds:
            ious = [box_iou(b, g) for _, g in objects]
            if ious and max(ious) >= iou:
                total += 1
                right += objects[int(np.argmax(ious))][0] == c
            for j, v in enumerate(ious):
                if v >= iou and ((im, j) not in best_per_gt or score > best_per_gt[(im, j)][0]):
                    best_per_gt[(im, j)] = (score, c)
    top1 = sum(by_image[im][j][0] == c for (im, j), (_, c) in best_per_gt.items())
    return (right / total if total else 0.0), (top1 / len(best_per_gt) if best_per_gt else 0.0)
