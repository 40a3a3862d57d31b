"""dlppf simulate calibration, dlppf calibrate and the calibrated GT of a turntable dataset; dlppf bench ppf."""
import json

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
