"""The distance sweep from the command line: a smoke sweep of paper.json's configurations (1 object, 2
steps, 1 repeat, the default compact detector) writes every report with sane values, the plots draw
Figure 20 and the distance curve from it, and bad input gives one clear error."""
import csv
import json
import pathlib
import subprocess
import sys


ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools" / "python"))


def smoke_config(tmp_path):
    """paper.json's configurations on the duck, two steps, one repeat; a peer on the 1 m crop of one step
    and a two-point curve."""
    c = json.loads((ROOT / "eval" / "configs" / "paper.json").read_text())
    c["protocol"].update({"objects": [3], "steps": 2})
    c["calibration"] = "nominal"
    c["defaults"] = {"repeats": 1, "quick_repeats": 1}
    for k in c["configurations"]:
        for key in ("repeats", "quick_repeats", "step_stride", "quick_step_stride"):
            k.pop(key, None)
        if "detections_file" in k:
            k["detections_file"] = str(tmp_path / "no_maskrcnn_detections.json")
    c["curve"] = {"from_mm": 200, "to_mm": 300, "step_mm": 100}
    # One peer on one sample: building OpenCV's or PCL's model takes 1-2 minutes here (PCL's peer runs in
    # the full sweep, reports/paper/estimators.md).
    c["estimators"] = {"methods": ["ppf", "opencv-ppf"], "on": ["crop_1000"], "step_stride": 2}
    path = tmp_path / "smoke.json"
    path.write_text(json.dumps(c))
    return path


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def test_smoke_sweep_and_plots(dlppf, detector_model, tmp_path):
    out = tmp_path / "sweep"
    # About a minute and a half on 2 cores (the baseline's PPF over the whole scene, OpenCV's PPF).
    p = subprocess.run([str(ROOT / "build" / "bin" / "dlppf"), "sweep", "--config", str(smoke_config(tmp_path)), "--out",
                        str(out), "--threads", "2", "--detector", str(detector_model)],
                       capture_output=True, text=True, timeout=1800)
    assert p.returncode == 0, p.stderr
    assert "2 samples" in p.stdout
    assert "skipped proposed_200_maskrcnn" in p.stdout  # no Mask R-CNN detections file given
    for f in ["table3.md", "table4.md", "table5.md", "ablations.md", "estimators.md", "detectors.md", "failures.md",
              "summary.json", "distance_curve.csv"]:
        assert (out / f).stat().st_size > 100, f
    s = json.loads((out / "summary.json").read_text())
    confs = s["configurations"]
    for name in ["vidal_1000", "vidal_850", "proposed_200", "crop_1000", "move_200_nocrop", "oracle_200", "curve_300",
                 "est_opencv-ppf@crop_1000"]:
        assert confs[name]["samples"] == (1 if name.startswith("est_") else 2), name
        for v in confs[name]["pass_5cm5deg_pct"] + confs[name]["pass_add_pct"]:
            assert v is None or 0 <= v <= 100
    # The detector finds the duck in the top views; with the move and the crop PPF gets it right.
    assert s["detectors"][0]["detector"] == "compact" and s["detectors"][0]["ap50_pct"] >= 50
    assert confs["proposed_200"]["located_pct"] == 100
    assert confs["proposed_200"]["pass_add_pct"][-1] == 100
    # Timings: the proposed PPF on the crop is far faster than the baseline's over the whole scene.
    assert confs["proposed_200"]["ppf_ms_median"] * 5 < confs["vidal_1000"]["ppf_ms_median"]
    assert "| paper: Vidal et al. [22] (1.0m) |" in (out / "table3.md").read_text()
    assert "| paper: Proposed method (ms) |" in (out / "table5.md").read_text()
    r = rows(out / "results" / "proposed_200.csv")
    assert len(r) == 2 and {x["obj_id"] for x in r} == {"3"}

    # The top views for an external detector: a BOP split that dlppf reads back.
    exported = tmp_path / "top"
    p = dlppf("sweep", "--config", smoke_config(tmp_path), "--export-top", exported)
    assert "wrote 2 top views" in p.stdout
    dlppf("dataset", "check", "--dataset", exported)
    assert len(list((exported / "test_top" / "000003" / "rgb").glob("*.png"))) == 2

    from dlppf.plots.__main__ import main
    assert main(["sweep", str(out)]) == 0
    for f in ["figure20.png", "distance_curve.png"]:
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f


def test_bad_config_and_missing_sweep(dlppf, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "dlppf-sweep-1", "configurations": [{"name": "a", "view": "sideways"}]}')
    p = dlppf("sweep", "--config", bad, "--out", tmp_path / "o", check=False)
    assert p.returncode != 0
    assert "bad.json: configurations[0].view: expected one of far, move, got 'sideways'" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
    from dlppf.plots.__main__ import main
    assert main(["sweep", str(tmp_path / "nothing")]) == 2
