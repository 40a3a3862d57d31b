"""A lab's dataset, end to end on the served simulated rig: `dlppf rig serve --sim` behind the rig
protocol, `dlppf collect --rig remote` (2 objects x 12 steps, the top view and the 0.2 m view),
`dlppf dataset from-recording` with the calibration of `dlppf calibrate all`, then `dlppf estimate` and
`dlppf eval` on the dataset. Its GT agrees with `simulate turntable --calibration`'s on the same seed
(both are calibrated estimates of the same true placement) within 0.5 mm / 0.1 deg, and the files are
BOP's (dlppf dataset check; the split names are HandSplitName's, which test_bop_toolkit_oracle.py runs
through bop_toolkit's parse_result_filename)."""
import json
import math
import signal
import subprocess
import time

import numpy as np
import pytest

from conftest import DLPPF

pytestmark = pytest.mark.slow  # the full tier only (conftest.py)


def _pose(cam, gt):
    """T_base_obj of one image: scene_camera's world->camera and scene_gt's model->camera."""
    T_cam_base = np.eye(4)
    T_cam_base[:3, :3] = np.array(cam["cam_R_w2c"]).reshape(3, 3)
    T_cam_base[:3, 3] = cam["cam_t_w2c"]
    T_cam_obj = np.eye(4)
    T_cam_obj[:3, :3] = np.array(gt["cam_R_m2c"]).reshape(3, 3)
    T_cam_obj[:3, 3] = gt["cam_t_m2c"]
    return np.linalg.inv(T_cam_base) @ T_cam_obj


def _angle_deg(R):
    return math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))


@pytest.fixture(scope="module")
def lab_dataset(dlppf, calibrated, exported_objects, tmp_path_factory):
    root, _ = calibrated
    d = tmp_path_factory.mktemp("lab")
    t0 = time.monotonic()
    proc = subprocess.Popen([str(DLPPF), "rig", "serve", "--sim", "--seed", "3", "--placement-noise", "2,2", "--port", "0", "--port-file", str(d / "port")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for _ in range(600):
            if (d / "port").exists() or proc.poll() is not None:
                break
            time.sleep(0.1)
        url = f"http://127.0.0.1:{int((d / 'port').read_text())}/RPC2"
        out = dlppf("collect", "--rig", "remote", "--url", url, "--calibration", root / "res", "--objects", "3,5",
                    "--steps", "12", "--repeats", "1", "--distances", "0.2", "--out", d / "rec", "--quiet").stdout
        assert "48 frames (0 kept from the interrupted run) of 2 objects" in out, out
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    dlppf("dataset", "from-recording", "--recording", d / "rec", "--calibration", root / "res",
          "--models", exported_objects / "models", "--out", d / "ds", "--robot-repeatability", "0.02,0.01")
    dlppf("estimate", "--dataset", d / "ds", "--split", "test_hand200", "--method", "ppf", "--out", d / "est.csv",
          "--quiet")
    dlppf("eval", "--dataset", d / "ds", "--split", "test_hand200", "--results", d / "est.csv",
          "--out", d / "eval.json", "--metrics", "5cm5deg")
    seconds = time.monotonic() - t0
    return d, root, seconds


def test_collect_to_eval_runs_within_five_minutes(lab_dataset):
    d, _, seconds = lab_dataset
    print(f"collect -> from-recording -> estimate -> eval: {seconds:.1f} s")
    assert seconds < 300
    report = json.loads((d / "eval.json").read_text())
    assert report["num_targets"] == 24
    assert report["metrics"]["5cm5deg"]["recall"] >= 0.85
    # A miss may only be the glue's near-symmetric half turn (the estimator's known ambiguity on the glue,
    # README: PPF): the position right, the pose turned over. A broken data path (frames, GT chain) shows otherwise.
    for smp in report["samples"]:
        if smp["te_mm"] < 50 and smp["re_deg"] < 5:
            continue
        assert smp["obj_id"] == 5 and smp["te_mm"] < 5 and smp["re_deg"] > 175, smp


def test_dataset_is_bop_and_carries_the_calibrated_gt(dlppf, lab_dataset):
    d, _, _ = lab_dataset
    ds = d / "ds"
    for split in ("test_top", "test_hand200"):
        dlppf("dataset", "check", "--dataset", ds, "--split", split)
        targets = json.loads((ds / f"test_targets_bop19_{split}.json").read_text())
        assert len(targets) == 24 and {t["obj_id"] for t in targets} == {3, 5}
        for scene in ("000003", "000005"):
            info = json.loads((ds / split / scene / "scene_gt_info.json").read_text())
            assert len(info) == 12 and all(v[0]["visib_fract"] > 0.5 for v in info.values())
            assert (ds / split / scene / "mask_visib" / "000000_000000.png").exists()
    # One object per scene, always visible: both splits have the same targets, so BOP's default file is written.
    default = json.loads((ds / "test_targets_bop19.json").read_text())
    assert default == json.loads((ds / "test_targets_bop19_test_top.json").read_text())
    cam = json.loads((ds / "camera_hand200.json").read_text())
    assert cam["width"] == 640 and cam["depth_decimation"] == 2
    gt = json.loads((ds / "recording_gt.json").read_text())
    for obj in ("3", "5"):
        p = gt["placements"][obj]
        assert p["rms_mm"] < 1.5 and max(p["sigma_translation_mm"]) < 1.0
    evals = json.loads((ds / "models_eval" / "models_info.json").read_text())
    assert sorted(evals) == ["3", "5"] and (ds / "models_eval" / "obj_000005.ply").exists()
    assert not (d / "ds.partial").exists()


def test_gt_agrees_with_simulate_turntable_calibration(dlppf, lab_dataset, tmp_path):
    d, root, _ = lab_dataset
    tt = tmp_path / "tt"
    dlppf("simulate", "turntable", "--out", tt, "--objects", "3,5", "--steps", "12", "--repeats", "1",
          "--distances", "0.2", "--calibration", root / "res", "--placement-noise", "2,2", "--seed", "3", "--quiet")
    worst_t = worst_r = 0.0
    for scene in ("000003", "000005"):
        for split in ("test_hand200", "test_top"):
            a_cam = json.loads((d / "ds" / split / scene / "scene_camera.json").read_text())
            a_gt = json.loads((d / "ds" / split / scene / "scene_gt.json").read_text())
            b_cam = json.loads((tt / split / scene / "scene_camera.json").read_text())
            b_gt = json.loads((tt / split / scene / "scene_gt.json").read_text())
            assert a_gt.keys() == b_gt.keys()
            for im in a_gt:
                A, B = _pose(a_cam[im], a_gt[im][0]), _pose(b_cam[im], b_gt[im][0])
                worst_t = max(worst_t, float(np.linalg.norm(A[:3, 3] - B[:3, 3])))
                worst_r = max(worst_r, _angle_deg(A[:3, :3].T @ B[:3, :3]))
    print(f"GT against simulate turntable --calibration: worst {worst_t:.3f} mm, {worst_r:.4f} deg")
    assert worst_t < 0.5 and worst_r < 0.1


def _rotvec(R):
    angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w / 2 if angle < 1e-12 else w * angle / (2 * math.sin(angle))


def test_gt_covariance_covers_the_true_error(dlppf, lab_dataset, tmp_path):
    """scene_gt_cov.json: one covariance per GT pose, positive definite, and the true GT within it.

    The truth is the simulated rig's: simulate turntable on the same seed and placement noise places the
    objects where the served simulator did and writes the true GT (scene_gt_true.json). Only the top view's
    camera is the same in both rigs (the eye-in-hand camera stands where each rig's robot put it), so the top
    view's GT error (omega, dt) is normalised by the stated 1-sigma; tools/calibration_study.py checks the
    eye-in-hand GT's over 30 seeds."""
    d, root, _ = lab_dataset
    tt = tmp_path / "tt"
    dlppf("simulate", "turntable", "--out", tt, "--objects", "3,5", "--steps", "12", "--repeats", "1",
          "--distances", "0.2", "--calibration", root / "res", "--placement-noise", "2,2", "--seed", "3", "--quiet")
    z = []
    for split in ("test_hand200", "test_top"):
        for scene in ("000003", "000005"):
            gt = json.loads((d / "ds" / split / scene / "scene_gt.json").read_text())
            cov = json.loads((d / "ds" / split / scene / "scene_gt_cov.json").read_text())
            true = json.loads((tt / split / scene / "scene_gt_true.json").read_text())
            assert cov.keys() == gt.keys()
            for im in gt:
                assert len(cov[im]) == len(gt[im]) == 1 and cov[im][0]["obj_id"] == gt[im][0]["obj_id"]
                C = np.array(cov[im][0]["cov"]).reshape(6, 6)
                assert np.allclose(C, C.T) and np.linalg.eigvalsh(C).min() > 0
                assert np.allclose(np.sqrt(np.diag(C)[3:]), cov[im][0]["sigma_t_mm"])
                if split != "test_top":
                    continue
                R_e, t_e = np.array(gt[im][0]["cam_R_m2c"]).reshape(3, 3), np.array(gt[im][0]["cam_t_m2c"])
                R_t, t_t = np.array(true[im][0]["cam_R_m2c"]).reshape(3, 3), np.array(true[im][0]["cam_t_m2c"])
                e = np.concatenate([_rotvec(R_t @ R_e.T), t_t - t_e])
                z.extend(e / np.sqrt(np.diag(C)))
    z = np.abs(np.array(z))
    print(f"top-view GT error / stated sigma over {len(z) // 6} poses: RMS {math.sqrt(np.mean(z ** 2)):.2f}, "
          f"max {z.max():.2f}")
    # One calibration: the poses share its error, so this is one draw, not a distribution.
    assert z.max() < 4.5


def test_calibrate_placement_from_the_recording(dlppf, lab_dataset, exported_objects, tmp_path):
    """`calibrate placement --recording`: each object's placement from the recording's own views, as
    from-recording calibrates it (recording_gt.json), with its covariance."""
    d, root, _ = lab_dataset
    out = dlppf("calibrate", "placement", "--recording", d / "rec", "--calibration", root / "res",
                "--models", exported_objects / "models", "--out", tmp_path / "pl").stdout
    assert "placement of object 3" in out and "placement of object 5" in out, out
    gt = json.loads((d / "ds" / "recording_gt.json").read_text())
    for obj in (3, 5):
        r = json.loads((tmp_path / "pl" / f"placement_result_obj_{obj:06d}.json").read_text())
        assert r["kind"] == "placement"
        assert np.allclose(r["T_table_obj"], gt["placements"][str(obj)]["T_table_obj"], atol=1e-9)
        C = np.array(r["covariance"]).reshape(6, 6)
        assert np.linalg.eigvalsh(C).min() > 0
        assert np.all(np.diag(C) >= np.diag(np.array(r["covariance_measurement"]).reshape(6, 6)))
    p = dlppf("calibrate", "placement", "--recording", d / "rec", "--calibration", tmp_path / "nothing",
              "--models", exported_objects / "models", "--out", tmp_path / "pl2", check=False)
    assert p.returncode != 0 and "--calibration" in p.stderr and not (tmp_path / "pl2").exists()


def test_from_recording_refuses_bad_input(dlppf, lab_dataset, exported_objects, tmp_path):
    d, root, _ = lab_dataset
    p = dlppf("dataset", "from-recording", "--recording", d / "rec", "--calibration", root / "res",
              "--models", exported_objects / "models", "--out", d / "ds", check=False)
    assert p.returncode == 2 and "exists already" in p.stderr
    bad = tmp_path / "rec"
    bad.mkdir()
    cap = json.loads((d / "rec" / "captures.json").read_text())
    cap["protocol"]["complete"] = False
    (bad / "captures.json").write_text(json.dumps(cap))
    p = dlppf("dataset", "from-recording", "--recording", bad, "--calibration", root / "res",
              "--models", exported_objects / "models", "--out", tmp_path / "ds", check=False)
    assert p.returncode == 2 and "collect --resume" in p.stderr and not (tmp_path / "ds").exists()
    assert not (tmp_path / "ds.partial").exists()
    p = dlppf("collect", "--rig", "remote", "--url", "http://127.0.0.1:1/RPC2", "--out", tmp_path / "r2", check=False)
    assert p.returncode == 2 and "no answer" in p.stderr
    p = dlppf("collect", "--objects", "12", "--out", tmp_path / "r3", check=False)
    assert p.returncode == 2 and "--models" in p.stderr
