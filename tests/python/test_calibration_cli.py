"""dlppf simulate calibration, dlppf calibrate and the calibrated GT of a turntable dataset; dlppf bench ppf."""
import json
import shutil

import pytest


def test_calibrate_all_meets_the_targets(calibrated):
    root, stdout = calibrated
    for kind, name in [("pivot", "pivot"), ("turntable", "turntable"), ("turntable", "turntable_board"), ("hand-eye", "hand_eye"),
                       ("top-camera", "top_camera"), ("placement", "placement")]:
        res = json.loads((root / "res" / f"{name}_result.json").read_text())
        assert res["format"] == "dlppf-calibration-1" and res["kind"] == kind
        assert res["stats"]["observations"] > 0 and res["stats"]["rms"] > 0
    report = (root / "res" / "report.md").read_text()
    assert "| hand-eye T_flange_cam |" in report and "Tsai" in report and "Shah" in report
    assert "board on the disc" in report
    truth = json.loads((root / "meas" / "truth.json").read_text())
    pivot = json.loads((root / "res" / "pivot_result.json").read_text())
    err = sum((a - b) ** 2 for a, b in zip(pivot["t_flange_tip_mm"], truth["t_flange_tip_mm"])) ** 0.5
    assert err < 0.2
    he = json.loads((root / "res" / "hand_eye_result.json").read_text())
    t_est = [he["T_flange_cam"][i] for i in (3, 7, 11)]
    t_true = [truth["T_flange_cam"][i] for i in (3, 7, 11)]
    assert sum((a - b) ** 2 for a, b in zip(t_est, t_true)) ** 0.5 < 0.5
    assert len(he["opencv"]) == 5


def test_calibrate_all_runs_the_subset_it_finds(dlppf, calibrated, tmp_path):
    """Board on the disc without pivot and touches: the board's result is the turntable calibration, and the
    placement on it agrees with the full calibration's."""
    root, _ = calibrated
    meas = tmp_path / "meas"
    shutil.copytree(root / "meas", meas)
    (meas / "pivot.json").unlink()
    (meas / "turntable.json").unlink()
    proc = dlppf("calibrate", "all", "--input", meas, "--out", tmp_path / "res")
    assert "hand-eye, top camera, turntable (board on the disc), placement" in proc.stdout
    assert "turntable_result.json from the board on the disc" in proc.stdout
    assert "no report.md" in proc.stdout and not (tmp_path / "res" / "report.md").exists()
    assert not (tmp_path / "res" / "pivot_result.json").exists()
    res = tmp_path / "res"
    assert json.loads((res / "turntable_result.json").read_text()) == json.loads(
        (res / "turntable_board_result.json").read_text())
    full = json.loads((root / "res" / "placement_result.json").read_text())["T_table_obj"]
    sub = json.loads((res / "placement_result.json").read_text())["T_table_obj"]
    assert sum((full[i] - sub[i]) ** 2 for i in (3, 7, 11)) ** 0.5 < 1.0
    # What a measurement needs and the folder lacks: one error, nothing written.
    (meas / "top_camera.json").unlink()
    p = dlppf("calibrate", "all", "--input", meas, "--out", tmp_path / "r2", check=False)
    assert p.returncode == 2 and "needs top_camera.json" in p.stderr and not (tmp_path / "r2").exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    p = dlppf("calibrate", "all", "--input", empty, "--out", tmp_path / "r3", check=False)
    assert p.returncode == 2 and "no measurements" in p.stderr


def test_calibrate_bad_input_names_the_field(dlppf, calibrated, tmp_path):
    root, _ = calibrated
    bad = tmp_path / "pivot.json"
    bad.write_text('{"format": "dlppf-pivot-1", "T_base_flange": [[1, 2, 3]]}')
    proc = dlppf("calibrate", "pivot", "--input", bad, "--out", tmp_path / "out.json", check=False)
    assert proc.returncode == 2 and "T_base_flange[0]" in proc.stderr and not (tmp_path / "out.json").exists()
    # A hand-eye result where a turntable result is expected.
    proc = dlppf("calibrate", "placement", "--input", root / "meas" / "placement.json",
                 "--hand-eye", root / "res" / "hand_eye_result.json",
                 "--turntable", root / "res" / "hand_eye_result.json", "--out", tmp_path / "p.json", check=False)
    assert proc.returncode == 2 and "kind" in proc.stderr and not (tmp_path / "p.json").exists()
    proc = dlppf("calibrate", "wobble", "--input", bad, "--out", tmp_path / "w.json", check=False)
    assert proc.returncode == 2 and "wobble" in proc.stderr


def test_turntable_dataset_carries_the_calibrated_gt(dlppf, calibrated, tmp_path):
    root, _ = calibrated
    out = tmp_path / "tt"
    proc = dlppf("simulate", "turntable", "--out", out, "--objects", "3", "--steps", "4", "--step-deg", "90",
                 "--repeats", "1", "--distances", "1.0,0.2", "--calibration", root / "res",
                 "--placement-noise", "2,2", "--quiet")
    assert "calibrated GT of the target" in proc.stdout
    scene = out / "test_hand200" / "000003"
    gt = json.loads((scene / "scene_gt.json").read_text())
    gt_true = json.loads((scene / "scene_gt_true.json").read_text())
    errors = json.loads((scene / "scene_gt_error.json").read_text())
    assert gt.keys() == gt_true.keys() == errors.keys()
    for im in gt:
        assert gt[im][0]["cam_t_m2c"] != gt_true[im][0]["cam_t_m2c"]  # calibrated, not copied
        assert errors[im][0]["te_mm"] < 1.0 and errors[im][0]["re_deg"] < 0.2
    rig = json.loads((out / "rig.json").read_text())
    assert rig["calibration"]["placements"]["3"]["placement_error_mm"] < 1.0
    dlppf("dataset", "check", "--dataset", out)


def test_bench_ppf_prints_the_table_and_details(dlppf, tmp_path):
    out = tmp_path / "tt"
    dlppf("simulate", "turntable", "--out", out, "--objects", "5", "--steps", "2", "--repeats", "1",
          "--distances", "0.2", "--quiet", "--no-masks")
    proc = dlppf("bench", "ppf", "--dataset", out, "--split", "test_hand200", "--methods", "ppf",
                 "--targets", out / "test_targets_turntable_test_hand200.json", "--out", tmp_path / "b.md",
                 "--details", tmp_path / "d.csv")
    assert "| ppf | 2 |" in proc.stdout and (tmp_path / "b.md").read_text() == proc.stdout
    lines = (tmp_path / "d.csv").read_text().splitlines()
    assert lines[0].startswith("method,scene_id,im_id,obj_id") and len(lines) == 3
    proc = dlppf("bench", "ppf", "--dataset", out, "--split", "test_hand200", "--methods", "ppf,nope", check=False)
    assert proc.returncode == 2 and "--method" in proc.stderr
