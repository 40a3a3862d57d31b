"""What both detectors share around their networks: the paper's input preprocessing and the detection
record a network-resolution mask becomes."""
import cv2
import numpy as np

from .data import DataError


def network_input(bgr, roi, width, height):
    """The paper's preprocessing for either network: a 3-channel BGR image, pixels outside `roi`
    (x, y, w, h) set to zero, converted to RGB and resized to the network's input size."""
    if bgr is None or bgr.ndim != 3 or bgr.shape[2] != 3:
        raise DataError("the detector needs a 3-channel image")
    if roi is not None:
        x, y, rw, rh = roi
        keep = np.zeros_like(bgr)
        keep[y:y + rh, x:x + rw] = bgr[y:y + rh, x:x + rw]
        bgr = keep
    return cv2.resize(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), (width, height), interpolation=cv2.INTER_AREA)


def detection_record(cls, score, mask, image_size, threshold):
    """A network-resolution mask (bool or probabilities, compared with `threshold` after resizing to the
    image's (w, h)) -> {category_id, score, bbox, mask}, or None when nothing is left of it."""
    full = cv2.resize(mask, image_size, interpolation=cv2.INTER_LINEAR) > threshold
    ys, xs = np.nonzero(full)
    if len(xs) == 0:
        return None
    bbox = [float(xs.min()), float(ys.min()), float(xs.max() - xs.min() + 1), float(ys.max() - ys.min() + 1)]
    return {"category_id": int(cls), "score": float(score), "bbox": bbox, "mask": full}
