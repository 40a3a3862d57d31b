"""The detector's Python side: COCO AP on hand-built cases, RLE, a tiny training run that resumes, the
ONNX export against torch (OpenCV DNN), and the C++ `dlppf detect` on the same model."""
import json
import os
import pathlib
import subprocess
import sys

import cv2
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools" / "python"))

from dlppf.detect import coco_eval, compact  # noqa: E402


def test_average_precision_on_hand_built_cases():
    g = {("a", 1): [[0, 0, 10, 10], [20, 20, 10, 10]]}
    perfect = {("a", 1): [(0.9, [0, 0, 10, 10]), (0.8, [20, 20, 10, 10])]}
    ap, ap50, ap75, rec = coco_eval.average_precision(g, perfect, coco_eval.box_iou)
    assert ap == pytest.approx(1.0) and ap50 == pytest.approx(1.0) and rec == pytest.approx(1.0)
    half = {("a", 1): [(0.9, [0, 0, 10, 10])]}
    ap, ap50, _, rec = coco_eval.average_precision(g, half, coco_eval.box_iou)
    assert ap50 == pytest.approx(51 / 101) and rec == pytest.approx(0.5)
    # A confident false positive first halves the precision at every recall.
    fp_first = {("a", 1): [(0.95, [50, 50, 10, 10]), (0.9, [0, 0, 10, 10]), (0.8, [20, 20, 10, 10])]}
    _, ap50, _, _ = coco_eval.average_precision(g, fp_first, coco_eval.box_iou)
    assert ap50 == pytest.approx(2 / 3, abs=1e-9)
    # A box shifted to IoU 0.6 counts at 0.5, 0.55 and 0.6 (IoU >= threshold, as COCOeval).
    shifted = {("a", 1): [(0.9, [0, 2.5, 10, 10]), (0.8, [20, 22.5, 10, 10])]}
    ap, ap50, ap75, _ = coco_eval.average_precision(g, shifted, coco_eval.box_iou)
    assert ap50 == pytest.approx(1.0) and ap75 == 0.0 and ap == pytest.approx(0.3)
    # The wrong class finds nothing.
    wrong = {("a", 2): [(0.9, [0, 0, 10, 10])]}
    assert coco_eval.average_precision(g, wrong, coco_eval.box_iou)[1] == 0.0


def test_class_accuracy_per_detection_and_top1_on_hand_built_cases():
    g = {("a", 1): [[0, 0, 10, 10]], ("a", 2): [[20, 20, 10, 10]], ("b", 3): [[0, 0, 10, 10]]}
    dets = {
        ("a", 1): [(0.9, [0, 0, 10, 10])],                              # right, the best for object 1
        ("a", 5): [(0.2, [0, 0, 10, 10]), (0.95, [20, 20, 10, 10])],    # a weak alternative; the best for 2
        ("a", 2): [(0.6, [20, 20, 10, 10]), (0.99, [50, 50, 10, 10])],  # right but second; one on nothing
        ("b", 3): [(0.5, [0, 2.5, 10, 10])],                            # IoU 0.6: counts
        ("c", 4): [(0.9, [0, 0, 10, 10])],                              # an image without objects
    }
    per_det, top1 = coco_eval.class_accuracy(g, dets)
    # 5 detections overlap an object by >= 0.5, 3 of them with its class; of the 3 objects found, the best
    # detection has the right class for objects 1 and 3 and the wrong one for object 2.
    assert per_det == pytest.approx(3 / 5) and top1 == pytest.approx(2 / 3)
    assert coco_eval.class_accuracy(g, {("a", 1): [(0.9, [60, 60, 5, 5])]}) == (0.0, 0.0)
    assert coco_eval.class_accuracy(g, {("a", 1): [(0.9, [0, 0, 10, 10])]}, iou=0.5) == (1.0, 1.0)


def _long_object(lower_class):
    """The outputs of tests/detect/compact_decode_test.cc: a bar of class 9 (rows 4-25, columns 10-15 of a
    40 x 30 grid) with heatmap maxima 0.9 and 0.8 at rows 8 and 20 and a saddle of 0.5 at row 14."""
    h, w = 30, 40
    sem, heat, off = np.zeros((10, h, w), np.float32), np.zeros((1, h, w), np.float32), np.zeros((2, h, w), np.float32)
    for c, (y0, y1, cy) in ((9, (4, 14, 8)), (lower_class, (15, 25, 20))):
        sem[c, y0:y1 + 1, 10:16] = 5.0
        for y in range(y0, y1 + 1):
            off[0, y, 10:16] = 12 - np.arange(10, 16)
            off[1, y, 10:16] = cy - y
    sem[0][sem[1:].max(0) <= 0] = 5.0
    for y in range(6, 23):
        heat[0, y, 12] = max(np.float32(0.9) - np.float32(0.05) * abs(y - 8), np.float32(0.8) - np.float32(0.05) * abs(y - 20))
    heat[0, 14, 12] = 0.5
    return sem, heat, off


def test_decoder_merges_peaks_on_one_ridge_as_the_cpp_one_does():
    merged = compact.decode(*_long_object(9), merge_ridge=0.2)
    assert len(merged) == 1 and merged[0][0] == 9 and merged[0][1] == pytest.approx(0.9)
    ys, xs = np.nonzero(merged[0][2])
    assert (ys.min(), ys.max(), xs.min(), xs.max()) == (4, 25, 10, 15)
    assert len(compact.decode(*_long_object(9), merge_ridge=0.0)) == 2
    assert len(compact.decode(*_long_object(9), merge_ridge=0.7)) == 2
    assert len(compact.decode(*_long_object(7), merge_ridge=0.2)) == 2
    sem, heat, off = _long_object(9)
    heat[0, 14, 12] = 0.05
    assert len(compact.decode(sem, heat, off, merge_ridge=0.2)) == 2


def test_rle_round_trip_and_coco_order():
    m = np.zeros((3, 4), bool)
    m[0, 1] = m[1, 1] = m[2, 3] = True
    rle = coco_eval.rle_encode(m)
    # Column-major, starting with a run of zeros: 3 (column 0), 2 set (rows 0-1 of column 1), 6 (row 2 of
    # column 1, columns 2 and rows 0-1 of column 3), 1 set (row 2 of column 3).
    assert rle == {"counts": [3, 2, 6, 1], "size": [3, 4]}
    assert (coco_eval.rle_decode(rle) == m).all()
    # The edges: a set first pixel starts with a run of 0; an empty and a full mask.
    assert coco_eval.rle_encode(np.eye(2, dtype=bool))["counts"] == [0, 1, 2, 1]
    assert coco_eval.rle_encode(np.zeros((2, 3), bool))["counts"] == [6]
    assert coco_eval.rle_encode(np.ones((2, 3), bool))["counts"] == [0, 6]
    assert coco_eval.rle_encode(np.zeros((0, 0), bool))["counts"] == [0]
    rng = np.random.default_rng(3)
    for _ in range(50):
        r = rng.random((int(rng.integers(1, 20)), int(rng.integers(1, 20)))) < rng.random()
        e = coco_eval.rle_encode(r)
        assert sum(e["counts"]) == r.size and all(c > 0 for c in e["counts"][1:])
        assert (coco_eval.rle_decode(e) == r).all()
    with pytest.raises(ValueError):
        coco_eval.rle_decode({"counts": [1, 2], "size": [3, 4]})


@pytest.fixture(scope="module")
def tiny_data(dlppf, tmp_path_factory):
    out = tmp_path_factory.mktemp("det") / "data"
    # 12 images of the nine and the banana, and one grasp pile (1280 x 960, loaded beside the 640 x 480 ones).
    dlppf("simulate", "detector-train", "--out", out, "--images", "12", "--piles", "1", "--heldout-occluders", "-1",
          "--quiet")
    return out


def _run_detect(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tools" / "python"))
    return subprocess.run(["/usr/bin/python3", "-m", "dlppf.detect", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=600)


def test_tiny_training_lowers_the_loss_and_resumes(tiny_data, tmp_path):
    model = tmp_path / "m"
    p = _run_detect("train", "--data", tiny_data, "--out", model, "--max-iterations", "8", "--quiet", "--threads", "1",
                    "--patience", "100")
    assert p.returncode == 0, p.stderr
    hist = json.loads(p.stdout.splitlines()[-1])["history"]
    assert hist[-1]["val_loss"] < hist[0]["val_loss"]
    p = _run_detect("train", "--data", tiny_data, "--out", model, "--max-iterations", "12", "--resume", "--quiet", "--patience", "100",
                    "--threads", "1")
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout.splitlines()[-1])
    assert res["iterations"] >= 12 and res["history"][0]["iterations"] == hist[0]["iterations"]
    sidecar = json.loads((model / "compact.json").read_text())
    assert sidecar["format"] == "dlppf-detector-1" and sidecar["version"] == 1 and sidecar["classes"] == list(range(1, 11))  # the nine and the banana
    p = _run_detect("train", "--data", tmp_path / "nothing", "--out", tmp_path / "x", "--quiet")
    assert p.returncode == 2 and "no such split" in p.stderr


def test_an_iteration_budget_gives_the_same_weights_every_run(tiny_data, tmp_path):
    """--iterations: the same command twice gives bit-identical weights (the wall clock plays no part), and a
    different seed does not; a budget of iterations and one of minutes together are refused."""
    import torch
    weights = []
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        p = _run_detect("train", "--data", tiny_data, "--out", tmp_path / name, "--iterations", "6", "--quiet",
                        "--threads", "2", "--patience", "100", "--seed", seed)
        assert p.returncode == 0, p.stderr
        assert json.loads(p.stdout.splitlines()[-1])["iterations"] == 6
        weights.append(torch.load(tmp_path / name / "best.pt"))
        sidecar = json.loads((tmp_path / name / "compact.json").read_text())
        assert sidecar["iteration_budget"] == 6 and sidecar["threads"] == 2
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])
    assert not all(torch.equal(weights[0][k], weights[2][k]) for k in weights[0])
    p = _run_detect("train", "--data", tiny_data, "--out", tmp_path / "x", "--iterations", "6", "--minutes", "1")
    assert p.returncode == 2 and "one budget" in p.stderr
    p = _run_detect("train", "--data", tiny_data, "--out", tmp_path / "x", "--iterations", "0")
    assert p.returncode == 2 and "--iterations must be >= 1" in p.stderr


def test_onnx_export_matches_torch_and_cpp_writes_bop_detections(dlppf, tiny_data, tmp_path):
    import torch
    model = tmp_path / "m"
    p = _run_detect("train", "--data", tiny_data, "--out", model, "--max-iterations", "4", "--quiet", "--threads", "1")
    assert p.returncode == 0, p.stderr
    state = torch.load(model / "best.pt")
    net = compact.CompactDetector(num_classes=compact.classes_of(state))
    assert compact.classes_of(state) == 10
    net.load_state_dict(state)
    net.eval()
    rgb = cv2.cvtColor(cv2.imread(str(tiny_data / "train_pbr" / "000000" / "rgb" / "000000.png")), cv2.COLOR_BGR2RGB)
    x = compact.normalise(cv2.resize(rgb, (640, 480), interpolation=cv2.INTER_AREA)[None])
    with torch.no_grad():
        ref = [t.numpy() for t in net(x)]
    dnn = cv2.dnn.readNetFromONNX(str(model / "compact.onnx"))
    dnn.setInput(x.numpy())
    out = dnn.forward(["semantic", "center", "offset"])
    for a, b in zip(ref, out):
        assert np.abs(a - b).max() < 1e-4
    dets = tmp_path / "d.json"
    dlppf("detect", "--model", model, "--dataset", tiny_data, "--split", "train_pbr", "--out", dets, "--min-score", "0.01",
          "--queries", tmp_path / "q.json")
    for d in json.loads(dets.read_text()):
        assert {"scene_id", "image_id", "category_id", "score", "bbox", "segmentation", "time"} <= d.keys()
        assert 1 <= d["category_id"] <= 10 and len(d["bbox"]) == 4
        h, w = d["segmentation"]["size"]
        assert sum(d["segmentation"]["counts"]) == h * w
    assert len(json.loads((tmp_path / "q.json").read_text())) == 13  # 12 images and the grasp pile
    bad = dlppf("detect", "--model", tmp_path / "none", "--dataset", tiny_data, "--split", "train_pbr",
                "--out", tmp_path / "x.json", check=False)
    assert bad.returncode == 2 and "compact.json" in bad.stderr and not (tmp_path / "x.json").exists()


@pytest.mark.slow
def test_lmo_set_trains_a_detector_with_its_object_ids(dlppf, tmp_path):
    """The lmo object set by the same path: detector-train renders LM-O's scans with their BOP ids, training
    makes a class per id up to 12 (absent ids unused), the export and `dlppf detect` (C++) use them."""
    import torch
    data = tmp_path / "lmo"
    dlppf("simulate", "detector-train", "--object-set", "lmo", "--out", data, "--images", "6", "--heldout-occluders",
          "-1", "--quiet")
    seen = set()
    for g in json.loads((data / "train_pbr" / "000000" / "scene_gt.json").read_text()).values():
        seen |= {int(x["obj_id"]) for x in g}
    assert seen and seen <= {1, 5, 6, 8, 9, 10, 11, 12}
    assert sorted(json.loads((data / "models" / "models_info.json").read_text()), key=int) == \
        ["1", "5", "6", "8", "9", "10", "11", "12"]
    model = tmp_path / "m"
    p = _run_detect("train", "--data", data, "--out", model, "--iterations", "3", "--quiet", "--threads", "1",
                    "--patience", "100")
    assert p.returncode == 0, p.stderr
    assert json.loads((model / "compact.json").read_text())["classes"] == list(range(1, 13))
    assert compact.classes_of(torch.load(model / "best.pt")) == 12
    dets = tmp_path / "d.json"
    dlppf("detect", "--model", model, "--dataset", data, "--split", "train_pbr", "--out", dets, "--min-score", "0.01")
    assert all(1 <= d["category_id"] <= 12 for d in json.loads(dets.read_text()))
    bad = dlppf("simulate", "detector-train", "--object-set", "ycbv", "--out", tmp_path / "x", "--quiet", check=False)
    assert bad.returncode != 0 and "expected paper, lmo or a models folder" in bad.stderr and not (tmp_path / "x").exists()


def test_maskrcnn_tiny_training_lowers_the_loss_resumes_and_infers(tiny_data, tmp_path):
    model = tmp_path / "mr"
    # The paper's network on a smaller input (160 x 120) and 16 instead of 200 proposals per image for its
    # heads (whose 12544 x 1024 layer took most of the time): this test in 21 s instead of 55 s on 2 cores.
    common = ["--arch", "maskrcnn", "--backbone", "mobilenet_v3", "--data", tiny_data, "--out", model, "--quiet",
              "--threads", "2", "--minutes", "30", "--lr", "0.1", "--input-size", "160x120", "--roi-samples", "16"]
    p = _run_detect("train", *common, "--max-iterations", "12")
    assert p.returncode == 0, p.stderr
    hist = json.loads(p.stdout.splitlines()[-1])["history"]
    assert [h["iterations"] for h in hist] == [1, 10]
    meta = json.loads((model / "maskrcnn.json").read_text())
    assert meta["format"] == "dlppf-maskrcnn-1" and meta["backbone"] == "mobilenet_v3" and meta["iterations"] == 12
    assert (meta["input_width"], meta["input_height"]) == (160, 120)
    assert meta["version"] == 2 and meta["norm"] == "batch" and meta["device"] == "cpu (2 threads)"
    assert meta["classes"] == list(range(1, 11))  # the nine and the banana, from the data's models
    p = _run_detect("train", *common, "--max-iterations", "20", "--resume")
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout.splitlines()[-1])
    assert res["iterations"] == 20 and [h["iterations"] for h in res["history"]] == [1, 10, 20]
    # The mean loss of the last ten iterations is below the first iteration's (a random network) and the
    # warm-up's (iterations 2-10; --lr 0.1 so that the 200-iteration warm-up moves the weights at all).
    first, warmup, last = (h["loss"] for h in res["history"])
    assert last < first and last < warmup, res["history"]
    dets = tmp_path / "mr.json"
    # Two images: a barely trained Mask R-CNN returns its 100 detections per image, each mask encoded.
    p = _run_detect("infer", "--model", model, "--dataset", tiny_data, "--split", "train_pbr", "--out", dets,
                    "--max-images", "2")
    assert p.returncode == 0, p.stderr
    assert "(maskrcnn)" in p.stdout
    assert {d["image_id"] for d in json.loads(dets.read_text())} <= {0, 1}
    for d in json.loads(dets.read_text()):
        assert 1 <= d["category_id"] <= 10 and sum(d["segmentation"]["counts"]) in (640 * 480, 1280 * 960)
    p = _run_detect("infer", "--model", tmp_path / "missing.pt", "--dataset", tiny_data, "--split", "train_pbr",
                    "--out", tmp_path / "x.json")
    assert p.returncode == 2 and "missing.pt" in p.stderr and not (tmp_path / "x.json").exists()


def test_maskrcnn_backbone_normalisation_trains_from_scratch_and_loads_version_1(tmp_path):
    # From scratch the backbone has trained batch norm (torchvision's FrozenBatchNorm2d with fresh weights is
    # the identity: the version-1 models had no normalisation and never detected anything); a version-1
    # model (no "norm" in its meta) is rebuilt with frozen statistics and loads.
    import torch
    from dlppf.detect import maskrcnn
    fresh = maskrcnn.build("mobilenet_v3", 96, 128, "batch")
    bns = [m for m in fresh.backbone.body.modules() if isinstance(m, torch.nn.BatchNorm2d)]
    assert len(bns) > 30 and all(m.weight.requires_grad for m in bns)
    old = maskrcnn.build("mobilenet_v3", 96, 128, "frozen")
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in old.modules())
    meta = {"format": maskrcnn.FORMAT, "version": 1, "arch": "maskrcnn", "backbone": "mobilenet_v3",
            "classes": list(range(1, 10)), "input_width": 128, "input_height": 96}
    torch.save({"model": old.state_dict(), "meta": meta}, tmp_path / "maskrcnn.pt")
    runner = maskrcnn.MaskRcnnRunner(tmp_path, threads=1)
    dets, _ = runner.detect(np.zeros((96, 128, 3), np.uint8))
    assert isinstance(dets, list)
    with pytest.raises(maskrcnn.DataError, match="normalisation"):
        maskrcnn.build("mobilenet_v3", 96, 128, "group")


def test_ooidh_python_matches_cpp_and_ignores_input_order(dlppf, tmp_path):
    from dlppf.detect.ooidh import build_query_list
    rng = np.random.default_rng(3)
    dets = []
    for i in range(14):
        c = int(rng.integers(1, 5))
        dets.append({"scene_id": 1, "image_id": 0, "category_id": c, "score": float(rng.choice([0.5, 0.9, rng.random()])),
                     "bbox": [float(rng.integers(0, 600)), float(rng.integers(0, 400)), 40.0, 30.0], "time": 0.01})
    counts, ref = build_query_list(dets)
    for _ in range(5):
        shuffled = [dets[i] for i in rng.permutation(len(dets))]
        assert build_query_list(shuffled)[1] == ref
    assert sum(counts.values()) == len(dets)
    assert [q["obj_id"] for q in ref] == sorted(q["obj_id"] for q in ref)
    for a, b in zip(ref, ref[1:]):
        if a["obj_id"] == b["obj_id"]:
            assert a["score"] >= b["score"] and b["instance"] == a["instance"] + 1
    # The C++ BuildQueryList on the same detections (dlppf detect --from-detections).
    f = tmp_path / "d.json"
    f.write_text(json.dumps(dets))
    dlppf("detect", "--from-detections", f, "--queries", tmp_path / "q.json")
    cpp = json.loads((tmp_path / "q.json").read_text())[0]["queries"]
    assert [(q["obj_id"], q["instance"], q["u"], q["v"]) for q in cpp] == [(q["obj_id"], q["instance"], q["u"], q["v"]) for q in ref]
    assert build_query_list(dets, allowed=[2])[1] == [dict(q, query_id=i) for i, q in enumerate(x for x in ref if x["obj_id"] == 2)]


def test_compare_writes_one_row_per_detector_and_rejects_a_bad_entry(tmp_path):
    entries = []
    for name, top1 in (("a", 0.9), ("b", None)):
        report = {"bbox_ap50": 0.5, "bbox_ap": 0.25, "segm_ap50": 0.4, "recall50": 0.75, "class_accuracy": 0.6,
                  "ms_per_image": 12.0}
        if top1 is not None:
            report["class_accuracy_top1"] = top1
        (tmp_path / f"{name}.json").write_text(json.dumps(report))
        (tmp_path / f"{name}_model.pt").write_bytes(b"\0" * 2_000_000)
        (tmp_path / f"{name}_model.json").write_text(json.dumps({"training_seconds": 90, "device": "cpu (2 threads)"}))
        entries += ["--entry", f"{name}={tmp_path / (name + '.json')},{tmp_path / (name + '_model.pt')}"]
    out = tmp_path / "detectors.md"
    p = _run_detect("compare", *entries, "--out", out, "--note", "a note")
    assert p.returncode == 0, p.stderr
    rows = [line for line in out.read_text().splitlines() if line.startswith("| a ") or line.startswith("| b ")]
    assert rows == ["| a | 1.5 | cpu (2 threads) | 0.500 | 0.250 | 0.400 | 0.750 | 0.600 | 0.900 | 12 | 2.0 |",
                    "| b | 1.5 | cpu (2 threads) | 0.500 | 0.250 | 0.400 | 0.750 | 0.600 | - (older report) | 12 | 2.0 |"]
    assert "a note" in out.read_text()
    bad = _run_detect("compare", "--entry", "no-equals-sign", "--out", tmp_path / "bad.md")
    assert bad.returncode != 0 and "--entry" in bad.stderr and not (tmp_path / "bad.md").exists()
    (tmp_path / "partial.json").write_text(json.dumps({"bbox_ap50": 0.5}))
    bad = _run_detect("compare", "--entry", f"p={tmp_path / 'partial.json'},{tmp_path / 'a_model.pt'}", "--out", tmp_path / "bad.md")
    assert bad.returncode == 2 and "not a `dlppf.detect evaluate` report" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "bad.md").exists()


def test_per_class_scores_on_table6_piles(dlppf, tmp_path):
    """Table 6's piles as a BOP split (dlppf simulate piles: trial 0 of the duck and of the banana), scored per
    class: detections equal to the GT's visible boxes of the ducks only give the duck AP50 1 and the banana 0,
    and the per-class table names both from the export's objects.json."""
    data = tmp_path / "piles"
    out = dlppf("simulate", "piles", "--out", data, "--piles", "1", "--pile", "2", "--seed", "1", "--quiet").stdout
    assert "2 pile views, 4 instances" in out, out
    scene = data / "test_top" / "000000"
    gt = json.loads((scene / "scene_gt.json").read_text())
    info = json.loads((scene / "scene_gt_info.json").read_text())
    assert [[g["obj_id"] for g in gt[im]] for im in ("0", "1")] == [[3, 10], [10, 3]]
    dets = [{"scene_id": 0, "image_id": int(im), "category_id": 3, "score": 0.9, "bbox": info[im][k]["bbox_visib"],
             "time": 0.01} for im in gt for k, g in enumerate(gt[im]) if g["obj_id"] == 3]
    (tmp_path / "dets.json").write_text(json.dumps(dets))
    p = _run_detect("evaluate", "--detections", tmp_path / "dets.json", "--dataset", data, "--split", "test_top",
                    "--out", tmp_path / "eval.json")
    assert p.returncode == 0, p.stderr
    per = json.loads((tmp_path / "eval.json").read_text())["per_class"]
    assert per["3"]["bbox_ap50"] == pytest.approx(1.0) and per["3"]["instances"] == 2
    assert per["10"]["bbox_ap50"] == 0.0 and per["10"]["recall50"] == 0.0 and per["10"]["instances"] == 2
    p = _run_detect("per-class", "--evaluation", tmp_path / "eval.json", "--dataset", data, "--title", "T",
                    "--out", tmp_path / "t.md")
    assert p.returncode == 0, p.stderr
    rows = (tmp_path / "t.md").read_text().splitlines()
    assert "| Duck | 3 | 2 | 1.000 |" in "\n".join(rows) and "| Banana | 10 | 2 | 0.000 |" in "\n".join(rows), rows
    (tmp_path / "old.json").write_text(json.dumps({"bbox_ap50": 0.5}))
    bad = _run_detect("per-class", "--evaluation", tmp_path / "old.json", "--dataset", data, "--title", "T",
                      "--out", tmp_path / "bad.md")
    assert bad.returncode == 2 and "per_class" in bad.stderr and not (tmp_path / "bad.md").exists()


# Of the pile objects at least 70 % in view, the fraction a detection of their class overlaps by IoU >= 0.5.
# The default model finds 10 of these 15 ducks and 9 of 13 bananas (over all 60 piles of Table 6: 0.66 and
# 0.69, reports/grasp/detector_piles.md); the tests' smaller model (600 images and 30 piles, 1100
# iterations) is held to less than half of that.
BANANA_PILE_RECALL = 0.3
DUCK_PILE_RECALL = 0.3


def test_default_detector_finds_the_banana_in_table6_piles(dlppf, detector_model, tmp_path):
    """Issue 26: the detector that locates Table 6's targets has the banana. On held-out piles (trials 0-2 of
    each object exactly as `dlppf grasp --seed 1` drops and views them; no training pile is one of them) it
    finds most bananas and ducks that are mostly in view, and a trial run with it locates its targets."""
    data = tmp_path / "piles"
    dlppf("simulate", "piles", "--out", data, "--piles", "3", "--seed", "1", "--quiet")
    dets = tmp_path / "dets.json"
    dlppf("detect", "--model", detector_model, "--dataset", data, "--split", "test_top", "--out", dets)
    assert 10 in json.loads((detector_model / "compact.json").read_text())["classes"]
    found = {(d["image_id"], d["category_id"]): d for d in json.loads(dets.read_text())}
    gt = json.loads((data / "test_top" / "000000" / "scene_gt.json").read_text())
    info = json.loads((data / "test_top" / "000000" / "scene_gt_info.json").read_text())
    # The objects at least 70 % in view, and whether a detection of their class overlaps their visible box.
    hits = {3: [0, 0], 10: [0, 0]}
    dets_all = json.loads(dets.read_text())
    for im in gt:
        for k, g in enumerate(gt[im]):
            if info[im][k]["visib_fract"] < 0.7:
                continue
            x, y, w, h = info[im][k]["bbox_visib"]
            best = 0.0
            for d in dets_all:
                if d["image_id"] != int(im) or d["category_id"] != g["obj_id"]:
                    continue
                bx, by, bw, bh = d["bbox"]
                iw = max(0.0, min(x + w, bx + bw) - max(x, bx))
                ih = max(0.0, min(y + h, by + bh) - max(y, by))
                best = max(best, iw * ih / (w * h + bw * bh - iw * ih))
            hits[g["obj_id"]][0] += 1
            hits[g["obj_id"]][1] += best >= 0.5
    assert hits[10][0] >= 5 and hits[3][0] >= 5, hits
    assert hits[10][1] >= BANANA_PILE_RECALL * hits[10][0], hits
    assert hits[3][1] >= DUCK_PILE_RECALL * hits[3][0], hits
    assert found
    # Table 6's default: the trials locate with this detector, the banana's too.
    dlppf("grasp", "--objects", "duck,banana", "--trials", "1", "--pile", "3", "--images", "0", "--detector", detector_model,
          "--out", tmp_path / "g", "--quiet")
    import csv
    rows = list(csv.DictReader((tmp_path / "g" / "trials.csv").open()))
    assert [r["object"] for r in rows] == ["duck", "banana"], rows
    assert all(r["located"] == "1" for r in rows), rows
    assert "the compact detector" in (tmp_path / "g" / "table6.md").read_text()
