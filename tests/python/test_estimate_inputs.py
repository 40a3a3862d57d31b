"""dlppf estimate on inputs nobody here made. --detections: BOP's "6D localisation with default detections"
on a BOP split, from a hand-written detections JSON (masks as COCO RLE, and boxes) and from `dlppf detect`'s
own output. --scene: one depth PNG or one PLY scan (OpenCV's rs1 from opencv-doc) with a model PLY. Bad
input gets one clear error and nothing written."""
import json
import pathlib

import cv2
import numpy as np
import pytest

SPLIT = "test_hand200"


def rle(mask):
    """COCO's uncompressed RLE (column-major runs, starting with a run of zeros), as BOP's detections hold."""
    flat = (mask.T.reshape(-1) > 0).astype(np.uint8)
    counts, value, run = [], 0, 0
    for v in flat:
        if v != value:
            counts.append(run)
            value, run = v, 0
        run += 1
    counts.append(run)
    return {"counts": [int(c) for c in counts], "size": [int(mask.shape[0]), int(mask.shape[1])]}


@pytest.fixture(scope="module")
def split(dlppf, tmp_path_factory):
    out = tmp_path_factory.mktemp("dets") / "ds"
    dlppf("simulate", "turntable", "--out", out, "--objects", "3,5", "--steps", "2", "--repeats", "1",
          "--distances", "0.2", "--occluders", "1", "--quiet")
    return out


def gt_detections(ds, split_name=SPLIT):
    """One detection per GT instance of every image: its visible mask and visible box, score 1 - 0.01 gt_id,
    and a lower-scored decoy of the same class (a box in the image's corner) that must not be used."""
    dets = []
    for scene in sorted((ds / split_name).iterdir()):
        gt = json.loads((scene / "scene_gt.json").read_text())
        info = json.loads((scene / "scene_gt_info.json").read_text())
        for im_id, instances in gt.items():
            for g, inst in enumerate(instances):
                if info[im_id][g]["px_count_visib"] == 0:
                    continue  # not in view: no detection (BOP's bbox_visib is [-1, -1, -1, -1] there)
                mask = cv2.imread(str(scene / "mask_visib" / f"{int(im_id):06d}_{g:06d}.png"), cv2.IMREAD_GRAYSCALE)
                dets.append({"scene_id": int(scene.name), "image_id": int(im_id), "category_id": inst["obj_id"],
                             "score": 1.0 - 0.01 * g, "bbox": info[im_id][g]["bbox_visib"], "segmentation": rle(mask),
                             "time": 0.25})
                decoy = np.zeros_like(mask)
                decoy[:20, :20] = 255
                dets.append({"scene_id": int(scene.name), "image_id": int(im_id), "category_id": inst["obj_id"],
                             "score": 0.001, "bbox": [0, 0, 20, 20], "segmentation": rle(decoy), "time": 0.25})
    return dets


@pytest.mark.parametrize("crop", ["detection-mask", "detection-box"])
def test_hand_written_detections_find_the_targets(dlppf, split, tmp_path, crop):
    dets = tmp_path / "dets.json"
    dets.write_text(json.dumps(gt_detections(split)))
    targets = split / f"test_targets_turntable_{SPLIT}.json"
    out = tmp_path / "est.csv"
    proc = dlppf("estimate", "--dataset", split, "--split", SPLIT, "--method", "ppf", "--detections", dets,
                 "--crop", crop, "--targets", targets, "--out", out)
    assert "built 2 models" in proc.stdout and "not in the time column" in proc.stdout
    lines = out.read_text().splitlines()
    n_targets = sum(t["inst_count"] for t in json.loads(targets.read_text()))
    assert lines[0] == "scene_id,im_id,obj_id,score,R,t,time" and len(lines) == 1 + n_targets
    # Each image's time holds the detections' 0.25 s once, plus the estimation's own.
    assert all(float(l.split(",")[6]) > 0.25 for l in lines[1:])
    dlppf("eval", "--dataset", split, "--split", SPLIT, "--results", out, "--targets", targets,
          "--out", tmp_path / "r.json", "--metrics", "add-s")
    recall = json.loads((tmp_path / "r.json").read_text())["metrics"]["add-s"]["recall"]
    assert recall >= 0.75, recall  # duck and glue from above at 0.2 m, as with the GT crops


def test_detections_run_on_a_split_whose_gt_is_withheld(dlppf, split, tmp_path):
    """BOP's newer test splits publish no scene_gt: the detection crops need only the cameras and depth."""
    import shutil
    hidden = tmp_path / "hidden"
    shutil.copytree(split, hidden)
    for f in list(hidden.glob(f"{SPLIT}/*/scene_gt*.json")):
        f.unlink()
    dets = tmp_path / "dets.json"
    dets.write_text(json.dumps(gt_detections(split)))
    targets = split / f"test_targets_turntable_{SPLIT}.json"
    out = tmp_path / "est.csv"
    dlppf("estimate", "--dataset", hidden, "--split", SPLIT, "--detections", dets, "--targets", targets, "--out", out)
    assert len(out.read_text().splitlines()) == 1 + sum(t["inst_count"] for t in json.loads(targets.read_text()))
    proc = dlppf("estimate", "--dataset", hidden, "--split", SPLIT, "--crop", "gt-mask", "--targets", targets,
                 "--out", tmp_path / "x.csv", check=False)
    assert proc.returncode == 2 and "scene_gt.json" in proc.stderr and not (tmp_path / "x.csv").exists()


def test_detect_output_drives_estimation(dlppf, split, detector_model, tmp_path):
    """`dlppf detect` on the top camera's split, then estimate from its detections: one estimate per
    detected target (at most inst_count), every one for a class that was detected in that image."""
    dets = tmp_path / "d.json"
    dlppf("detect", "--model", detector_model, "--dataset", split, "--split", "test_top", "--out", dets,
          "--min-score", "0.05")
    detected = {(d["scene_id"], d["image_id"], d["category_id"]) for d in json.loads(dets.read_text())}
    assert detected
    out = tmp_path / "est.csv"
    # The detector knows nine classes, the split's models two: the others are skipped when asked, else refused.
    refused = dlppf("estimate", "--dataset", split, "--split", "test_top", "--detections", dets, "--out", out, check=False)
    models = {int(k) for k in json.loads((split / "models" / "models_info.json").read_text())}
    if {d[2] for d in detected} - models:
        assert refused.returncode == 2 and "--skip-unknown-classes" in refused.stderr and not out.exists()
    dlppf("estimate", "--dataset", split, "--split", "test_top", "--method", "ppf", "--detections", dets,
          "--skip-unknown-classes", "--out", out)
    rows = [l.split(",") for l in out.read_text().splitlines()[1:]]
    assert rows and all((int(r[0]), int(r[1]), int(r[2])) in detected for r in rows)
    targets = json.loads((split / "test_targets_bop19_test_top.json").read_text())
    with_detection = [t for t in targets if (t["scene_id"], t["im_id"], t["obj_id"]) in detected]
    assert len(rows) == sum(t["inst_count"] for t in with_detection)
    dlppf("eval", "--dataset", split, "--split", "test_top", "--results", out, "--out", tmp_path / "r.json",
          "--metrics", "add-s,mssd")


def _bad(dets, **change):
    d = dict(dets[0], **change)
    return [d] + dets[1:]


@pytest.mark.parametrize("mutate, needle", [
    (lambda d: _bad(d, image_id=999), "image_id 999"),
    (lambda d: _bad(d, scene_id=77), "scene_id"),
    (lambda d: _bad(d, category_id=42), "category_id"),
    (lambda d: _bad(d, segmentation={"counts": [5, 3], "size": [480, 640]}), "segmentation"),
    (lambda d: _bad(d, segmentation={"counts": [240 * 320], "size": [240, 320]}), "segmentation.size"),
    (lambda d: _bad(d, bbox=[1, 2, 3]), "bbox"),
])
def test_bad_detections_get_one_clear_error(dlppf, split, tmp_path, mutate, needle):
    dets = tmp_path / "bad.json"
    dets.write_text(json.dumps(mutate(gt_detections(split))))
    out = tmp_path / "est.csv"
    proc = dlppf("estimate", "--dataset", split, "--split", SPLIT, "--detections", dets, "--out", out, check=False)
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1 and "bad.json" in err[0] and needle in err[0], proc.stderr
    assert not out.exists()


def test_crop_and_detections_must_agree(dlppf, split, tmp_path):
    proc = dlppf("estimate", "--dataset", split, "--split", SPLIT, "--crop", "detection-box", "--out",
                 tmp_path / "x.csv", check=False)
    assert proc.returncode == 2 and "--detections" in proc.stderr and not (tmp_path / "x.csv").exists()
    dets = tmp_path / "d.json"
    dets.write_text("[]")
    proc = dlppf("estimate", "--dataset", split, "--split", SPLIT, "--crop", "gt-mask", "--detections", dets,
                 "--out", tmp_path / "x.csv", check=False)
    assert proc.returncode == 2 and "--crop" in proc.stderr and not (tmp_path / "x.csv").exists()


OPENCV_DATA = pathlib.Path("/usr/share/doc/opencv-doc/examples/surface_matching/data")


def read_pose(path):
    j = json.loads(path.read_text())
    assert j["format"] == "dlppf-scene-pose-1"
    return np.array(j["R_scene_model"]).reshape(3, 3), np.array(j["t_scene_model_mm"])


def read_ascii_ply_points(path):
    """x y z of an ASCII PLY's vertices (OpenCV's sample files)."""
    data = pathlib.Path(path).read_text()
    header, body = data.split("end_header\n", 1)
    lines = header.splitlines()
    assert "format ascii 1.0" in lines
    start = next(i for i, l in enumerate(lines) if l.startswith("element vertex"))
    n = int(lines[start].split()[-1])
    props = []
    for l in lines[start + 1:]:
        if not l.startswith("property"):
            break
        props.append(l.split()[-1])
    values = np.array([r.split()[:len(props)] for r in body.split("\n")[:n]], float)
    return values[:, [props.index("x"), props.index("y"), props.index("z")]]


@pytest.mark.skipif(not (OPENCV_DATA / "rs1_normals.ply").exists(), reason="opencv-doc is not installed")
def test_scene_ply_finds_the_parasaurolophus_in_rs1(dlppf, tmp_path):
    """A real scan: the model in the found pose lies on the scan (a third of its vertices within 3 mm of a
    scan point: the side facing the sensor), the same pose every run, and an overlay with the model drawn."""
    from scipy import spatial
    out = tmp_path / "pose.json"
    args = ("estimate", "--scene", OPENCV_DATA / "rs1_normals.ply", "--model", OPENCV_DATA / "parasaurolophus_6700.ply")
    printed = dlppf(*args, "--out", out).stdout
    assert "T_scene_model" in printed and "pose.png" in printed
    R, t = read_pose(out)
    assert abs(np.linalg.det(R) - 1) < 1e-6
    scan = read_ascii_ply_points(OPENCV_DATA / "rs1_normals.ply")
    model = read_ascii_ply_points(OPENCV_DATA / "parasaurolophus_6700.ply")
    d, _ = spatial.cKDTree(scan).query(model @ R.T + t)
    assert (d < 3.0).mean() > 0.33, (d < 3.0).mean()
    dlppf(*args, "--out", tmp_path / "again.json")
    assert read_pose(tmp_path / "again.json")[1].tolist() == t.tolist()
    overlay = cv2.imread(str(tmp_path / "pose.png"))
    green = (overlay[:, :, 1] == 255) & (overlay[:, :, 0] < 100) & (overlay[:, :, 2] < 100)
    assert overlay.shape == (480, 640, 3) and green.sum() > 2000


@pytest.mark.parametrize("method", ["ppf", "ppf-scene"])
def test_scene_depth_png_finds_the_duck(dlppf, split, tmp_path, method):
    """A simulated depth PNG with the split's camera.json (its depth scale and decimation): the duck's pose
    within 5 mm and 5 deg of the GT, in the camera's frame, with the crop's and the whole-scene settings;
    the RGB image under the overlay."""
    scene = split / SPLIT / "000003"
    gt = json.loads((scene / "scene_gt.json").read_text())["0"][0]
    out = tmp_path / "duck.json"
    dlppf("estimate", "--scene", scene / "depth" / "000000.png", "--camera", split / "camera_hand200.json",
          "--rgb", scene / "rgb" / "000000.png", "--model", split / "models" / "obj_000003.ply", "--out", out,
          "--method", method)
    R, t = read_pose(out)
    R_gt = np.array(gt["cam_R_m2c"]).reshape(3, 3)
    t_gt = np.array(gt["cam_t_m2c"])
    angle = np.degrees(np.arccos(np.clip(0.5 * (np.trace(R @ R_gt.T) - 1), -1, 1)))
    assert np.linalg.norm(t - t_gt) < 5.0 and angle < 5.0, (t, t_gt, angle)
    assert cv2.imread(str(tmp_path / "duck.png")).shape == (480, 640, 3)


@pytest.mark.parametrize("extra, needle", [
    (["--scene", "{tmp}/scan.txt"], "expected a depth .png or a .ply"),
    (["--scene", "{depth}"], "--camera"),
    (["--scene", "{depth}", "--intrinsics", "1,2,3"], "--intrinsics"),
    (["--scene", "{depth}", "--intrinsics", "400,400,320,240"], "--depth-scale"),
    (["--scene", "{tmp}/broken.ply"], "broken.ply"),
    (["--scene", "{depth}", "--camera", "{camera}", "--dataset", "{tmp}"], "--dataset"),
    (["--model", "{model}"], "--model"),
])
def test_scene_bad_input_gets_one_clear_error(dlppf, split, tmp_path, extra, needle):
    (tmp_path / "broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n")
    values = {"tmp": tmp_path, "depth": split / SPLIT / "000003" / "depth" / "000000.png",
              "camera": split / "camera_hand200.json", "model": split / "models" / "obj_000003.ply"}
    args = [a.format(**values) for a in extra]
    if "--model" not in args:
        args += ["--model", str(values["model"])]
    if "--scene" not in args:
        args += ["--dataset", str(split), "--split", SPLIT]
    out = tmp_path / "pose.json"
    proc = dlppf("estimate", *args, "--out", out, check=False)
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1 and needle in err[0], proc.stderr
    assert not out.exists() and not (tmp_path / "pose.png").exists()


def test_tiff_depth_gives_the_same_estimates_and_scores(dlppf, split, tmp_path):
    """BOP datasets (ITODD) and BlenderProc write depth as TIFF as well as PNG: estimate and eval read it."""
    import shutil
    tif = tmp_path / "tif"
    shutil.copytree(split, tif)
    converted = 0
    for png in sorted((tif / SPLIT).glob("*/depth/*.png")):
        depth = cv2.imread(str(png), cv2.IMREAD_UNCHANGED)
        assert depth.dtype == np.uint16
        assert cv2.imwrite(str(png.with_suffix(".tif")), depth)
        png.unlink()
        converted += 1
    assert converted > 0
    targets = split / f"test_targets_turntable_{SPLIT}.json"
    rows, recalls = {}, {}
    for name, ds in (("png", split), ("tif", tif)):
        out = tmp_path / f"{name}.csv"
        dlppf("estimate", "--dataset", ds, "--split", SPLIT, "--crop", "gt-mask", "--targets", targets,
              "--threads", "1", "--out", out)
        rows[name] = [l.rsplit(",", 1)[0] for l in out.read_text().splitlines()]  # all but the time
        dlppf("eval", "--dataset", ds, "--split", SPLIT, "--results", out, "--targets", targets,
              "--out", tmp_path / f"{name}.json", "--metrics", "vsd,add-s")
        recalls[name] = json.loads((tmp_path / f"{name}.json").read_text())["metrics"]
    assert len(rows["png"]) > 1 and rows["tif"] == rows["png"]
    assert recalls["tif"] == recalls["png"]


def test_a_wrong_split_is_named_with_the_splits_there_are(dlppf, split, tmp_path):
    (tmp_path / "empty.csv").write_text("scene_id,im_id,obj_id,score,R,t,time")
    for command in (["estimate", "--method", "ppf"], ["eval", "--results", tmp_path / "empty.csv"]):
        proc = dlppf(*command, "--dataset", split, "--split", "test_hand_200", "--out", tmp_path / "x.out",
                     check=False)
        err = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(err) == 1, proc.stderr
        assert "split 'test_hand_200'" in err[0] and "splits are test_hand200, test_top" in err[0], err[0]
        assert "dlppf names it test_hand200 now" in err[0], err[0]  # dlppf's old name
        assert not (tmp_path / "x.out").exists()


def test_results_check_counts_the_splits_targets(dlppf, split, tmp_path):
    results = tmp_path / "gt_tt-test-hand200.csv"
    dlppf("results", "from-gt", "--dataset", split, "--split", SPLIT, "--out", results,
          "--targets", split / f"test_targets_turntable_{SPLIT}.json")
    targets = json.loads((split / f"test_targets_turntable_{SPLIT}.json").read_text())
    n = sum(t["inst_count"] for t in targets)
    # The split comes from the name, as eval_bop19_pose.py takes it.
    proc = dlppf("results", "check", results, "--dataset", split,
                 "--targets", split / f"test_targets_turntable_{SPLIT}.json")
    assert "split folder test_hand200" in proc.stdout, proc.stdout
    assert f"split {SPLIT}: {n} of {n} target instances estimated, 0 estimates of no target" in proc.stdout
    # dlppf's old split name "test_hand_200" in a result name is cut at its '_': split folder test_hand.
    old = tmp_path / "gt_tt-test-hand_200.csv"
    old.write_text(results.read_text())
    proc = dlppf("results", "check", old, "--dataset", split, check=False)
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1 and "split 'test_hand'" in err[0] and SPLIT in err[0], proc.stderr


def test_dataset_gt_info_restores_what_the_simulator_wrote(dlppf, split, tmp_path):
    """`dlppf dataset gt-info` on a split stripped of scene_gt_info and masks: bop_toolkit's rule (pixel
    centres at i + 0.5) against the simulator's own (rays through i): the same instances, visibilities within
    a few %, boxes within a few pixels, visible masks overlapping."""
    import shutil
    ds = tmp_path / "stripped"
    shutil.copytree(split, ds)
    for scene in (ds / SPLIT).iterdir():
        (scene / "scene_gt_info.json").unlink()
        shutil.rmtree(scene / "mask")
        shutil.rmtree(scene / "mask_visib")
    proc = dlppf("dataset", "gt-info", "--dataset", ds, "--split", SPLIT)
    assert "scene_gt_info and masks of" in proc.stdout, proc.stdout
    compared = 0
    for scene in sorted((split / SPLIT).iterdir()):
        ours = json.loads((ds / SPLIT / scene.name / "scene_gt_info.json").read_text())
        sim = json.loads((scene / "scene_gt_info.json").read_text())
        assert ours.keys() == sim.keys()
        for im, infos in sim.items():
            assert len(ours[im]) == len(infos)
            for g, (a, b) in enumerate(zip(ours[im], infos)):
                if b["visib_fract"] < 0.1:
                    continue
                assert abs(a["visib_fract"] - b["visib_fract"]) < 0.05, (scene.name, im, g, a, b)
                assert max(abs(x - y) for x, y in zip(a["bbox_visib"], b["bbox_visib"])) <= 3, (a, b)
                name = f"{int(im):06d}_{g:06d}.png"
                m_ours = cv2.imread(str(ds / SPLIT / scene.name / "mask_visib" / name), cv2.IMREAD_UNCHANGED) > 0
                m_sim = cv2.imread(str(scene / "mask_visib" / name), cv2.IMREAD_UNCHANGED) > 0
                assert (m_ours & m_sim).sum() / (m_ours | m_sim).sum() > 0.9
                compared += 1
    assert compared >= 4
    # It does not overwrite unless asked; a bad tolerance is refused.
    proc = dlppf("dataset", "gt-info", "--dataset", ds, "--split", SPLIT, check=False)
    assert proc.returncode == 2 and "--overwrite" in proc.stderr
    dlppf("dataset", "gt-info", "--dataset", ds, "--split", SPLIT, "--overwrite", "--no-masks")
    proc = dlppf("dataset", "gt-info", "--dataset", ds, "--split", SPLIT, "--overwrite", "--delta", "0", check=False)
    assert proc.returncode == 2 and "--delta" in proc.stderr
