"""The dlppf command line: help texts, the catalogue table, and bad input handled as one clear error."""
import json
import os
import pathlib

import pytest


def test_help_lists_subcommands(dlppf):
    out = dlppf("--help").stdout
    for cmd in ("objects", "dataset"):
        assert cmd in out
    for cmd in ("objects", "dataset"):
        assert "usage: dlppf " + cmd in dlppf(cmd, "--help").stdout


def test_objects_show_prints_table(dlppf):
    out = dlppf("objects", "show", "--cell-size", "4").stdout
    rows = [l for l in out.splitlines() if l.startswith("| ") and l[2].isdigit()]
    assert len(rows) == 9
    assert "Teapot" in rows[0] and "153.0 x 92.0 x 114.0" in rows[0]
    assert "Phone" in rows[8] and "95.0 x 191.0 x 231.0" in rows[8]


@pytest.mark.parametrize("args, needle", [
    (["objects", "export"], "--out"),
    (["objects", "export", "--out", "{tmp}/x", "--cell-size", "nan"], "--cell-size"),
    (["objects", "export", "--out", "{tmp}/x", "--cell-size", "-2"], "--cell-size"),
    (["objects", "export", "--out", "{tmp}/x", "--ids", "3,x"], "--ids"),
    (["objects", "export", "--out", "{tmp}/x", "--ids", "12"], "obj_id"),
    (["objects", "export", "--out", "{tmp}/x", "--bogus", "1"], "--bogus"),
    (["objects", "frobnicate"], "frobnicate"),
    (["dataset", "check", "--dataset", "{tmp}/missing"], "missing"),
    (["nosuchcommand"], "nosuchcommand"),
    (["grasp", "--objects", "duck"], "--out"),
    (["grasp", "--out", "{tmp}/x", "--objects", "teapot"], "no grasps are defined for object 1"),
    (["grasp", "--out", "{tmp}/x", "--objects", "pear"], "pear"),
    (["grasp", "--out", "{tmp}/x", "--trials", "0"], "--trials"),
    (["grasp", "--out", "{tmp}/x", "--pile", "2.5"], "--pile"),
    (["grasp", "--out", "{tmp}/x", "--distance", "nan"], "--distance"),
    (["grasp", "--out", "{tmp}/x", "--locate", "detector"], "--detector"),
    (["grasp", "--out", "{tmp}/x"], "locate oracle"),  # the detector is the default: it needs a model
    (["simulate", "piles", "--out", "{tmp}/x", "--objects", "pear"], "pear"),
    (["simulate", "piles", "--out", "{tmp}/x", "--piles", "0"], "piles"),
    (["simulate", "piles", "--out", "{tmp}/x", "--split", "a/b"], "split"),
    (["simulate", "detector-train", "--out", "{tmp}/x", "--object-set", "lmo", "--piles", "5"], "--piles"),
    (["grasp", "--out", "{tmp}/x", "--locate", "nearby"], "locate"),
    (["grasp", "--out", "{tmp}/x", "--locate", "oracle", "--force-limit", "-5"], "force_limit_n"),
    (["grasp", "--out", "{tmp}/x", "--gripper", "vacuum"], "--gripper"),
    (["grasp", "--out", "{tmp}/x", "--gripper", "suction,suction"], "twice"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(dlppf, tmp_path, args, needle):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    proc = dlppf(*args, check=False)
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and needle in err[0], proc.stderr
    assert not (tmp_path / "x").exists()


def test_dataset_check_reports_broken_json(dlppf, exported_objects, tmp_path):
    ok = dlppf("dataset", "check", "--dataset", exported_objects).stdout
    assert "9 models" in ok
    broken = tmp_path / "ds" / "models"
    broken.mkdir(parents=True)
    (broken / "models_info.json").write_text('{"1": {"diameter": "big"}}')
    proc = dlppf("dataset", "check", "--dataset", tmp_path / "ds", check=False)
    assert proc.returncode == 2
    assert "models_info.json" in proc.stderr and "diameter" in proc.stderr


def test_simulate_turntable_preview_and_render(dlppf, tmp_path):
    out = tmp_path / "tt"
    proc = dlppf("simulate", "turntable", "--out", out, "--objects", "3,5", "--steps", "2", "--repeats", "1",
                 "--distances", "0.85,0.2", "--quiet")
    assert "3 splits x 4 samples" in proc.stdout
    for split in ("test_top", "test_hand850", "test_hand200"):
        assert sorted(p.name for p in (out / split).iterdir()) == ["000003", "000005"]
        assert len(list((out / split / "000003" / "rgb").iterdir())) == 2
    assert (out / "rig.json").exists() and not (tmp_path / "tt.partial").exists()
    check = dlppf("dataset", "check", "--dataset", out, "--split", "test_hand200").stdout
    assert "2 scenes, 4 images, 4 GT instances" in check
    dlppf("dataset", "preview", out, "--out", tmp_path / "sheet.png")
    assert (tmp_path / "sheet.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    dlppf("render", "--model", out / "models" / "obj_000003.ply", "--out", tmp_path / "duck.png",
          "--depth-out", tmp_path / "duck_depth.png")
    assert (tmp_path / "duck.png").stat().st_size > 1000


@pytest.mark.parametrize("args, needle", [
    (["simulate", "turntable", "--out", "{tmp}/x", "--objects", "0"], "objects"),
    (["simulate", "turntable", "--out", "{tmp}/x", "--objects", "9-3"], "--objects"),
    (["simulate", "turntable", "--out", "{tmp}/x", "--repeats", "-1"], "repeats"),
    (["simulate", "turntable", "--out", "{tmp}/x", "--distances", "nan"], "--distances"),
    (["simulate", "turntable", "--out", "{tmp}/x", "--stereo", "laser"], "--stereo"),
    (["render", "--model", "{tmp}/missing.ply", "--out", "{tmp}/x.png"], "missing.ply"),
    (["render", "--model", "{tmp}", "--out", "{tmp}/x.png"], "directory"),
    (["dataset", "preview", "{tmp}", "--out", "{tmp}/x.png"], "no split"),
])
def test_simulate_and_render_bad_input(dlppf, tmp_path, args, needle):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    proc = dlppf(*args, check=False)
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and needle in err[0], proc.stderr
    assert not (tmp_path / "x").exists() and not (tmp_path / "x.png").exists()


def test_simulate_noise_table_follows_the_rms_law_per_mode(dlppf):
    """`dlppf simulate noise`: each native mode within 10 % of its RMS law; the D435's 320x240 (640x480
    decimated by 2) at 0.60 of the 640x480 law (median of four), not the doubled noise of a 320x240 mode."""
    out = dlppf("simulate", "noise", "--frames", "1").stdout.splitlines()
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in out[2:]]
    assert len(rows) >= 16
    for mode, delivered, z, law, measured, output, ratio, bias in rows:
        assert abs(float(measured) / float(law) - 1) < 0.1, (mode, z)
        if "decimated" in mode:
            assert delivered == "320x240" and abs(float(ratio) - 0.60) < 0.06, (mode, z, ratio)
            assert float(bias) < 0
        else:
            assert abs(float(ratio) - 1) < 0.1, (mode, z, ratio)
    assert any("decimated" in r[0] and r[2] == "1.00" and abs(float(r[5]) - 0.6 * 3.58) < 0.25 for r in rows)
    bad = dlppf("simulate", "noise", "--frames", "0", check=False)
    assert bad.returncode == 2 and "--frames" in bad.stderr


@pytest.fixture(scope="module")
def small_split(dlppf, tmp_path_factory):
    out = tmp_path_factory.mktemp("eval") / "ds"
    dlppf("simulate", "turntable", "--out", out, "--objects", "3,5", "--steps", "2", "--repeats", "1",
          "--distances", "0.2", "--quiet")
    return out


def test_eval_gt_scores_100_and_perturbed_as_predicted(dlppf, small_split, tmp_path):
    gt = tmp_path / "gt.csv"
    dlppf("results", "from-gt", "--dataset", small_split, "--split", "test_hand200", "--out", gt)
    out = dlppf("eval", "--dataset", small_split, "--split", "test_hand200", "--results", gt,
                "--out", tmp_path / "gt.json", "--per-object").stdout
    assert "| Metric (%) | Duck | Glue | Average |" in out
    for row in [l for l in out.splitlines() if l.startswith("| ") and "Metric" not in l]:
        assert row.count("100.00") == 3, row
    report = json.loads((tmp_path / "gt.json").read_text())
    assert report["AR"] == 1.0 and report["num_targets"] == 4 and len(report["samples"]) == 4
    assert (tmp_path / "gt.md").read_text().startswith("| Metric (%) |")
    moved = tmp_path / "moved.csv"
    dlppf("results", "from-gt", "--dataset", small_split, "--split", "test_hand200", "--out", moved,
          "--translation", "40", "--rotation", "4")
    dlppf("eval", "--dataset", small_split, "--split", "test_hand200", "--results", moved,
          "--out", tmp_path / "moved.json", "--metrics", "5cm5deg,3cm3deg")
    metrics = json.loads((tmp_path / "moved.json").read_text())["metrics"]
    assert metrics["5cm5deg"]["recall"] == 1.0 and metrics["3cm3deg"]["recall"] == 0.0


@pytest.mark.parametrize("line, needle", [
    ("3,0,3,1.0,1 0 0 0 1 0 0 0 1,0 0 nan,-1", "line 2 t"),
    ("3,0,3,1.0,1 0 0 0 1 0 0 0 1,0 0 inf,-1", "line 2 t"),
    ("3,0,3,1.0,2 0 0 0 1 0 0 0 1,0 0 0,-1", "line 2 R"),
    ("3,0,3,1.0,1 0 0 0 1 0 0 0 1,0 0 0", "line 2"),
])
def test_eval_rejects_bad_results_with_line_number(dlppf, small_split, tmp_path, line, needle):
    bad = tmp_path / "bad.csv"
    bad.write_text("scene_id,im_id,obj_id,score,R,t,time\n" + line + "\n")
    proc = dlppf("eval", "--dataset", small_split, "--split", "test_hand200", "--results", bad,
                 "--out", tmp_path / "r.json", check=False)
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "bad.csv" in err[0] and needle in err[0], proc.stderr
    assert not (tmp_path / "r.json").exists()


def test_ppf_train_writes_a_model_and_rejects_bad_input(dlppf, exported_objects, tmp_path):
    out = tmp_path / "duck.ppf"
    msg = dlppf("ppf", "train", "--model", exported_objects / "models" / "obj_000003.ply", "--out", out).stdout
    assert "points" in msg and out.read_bytes()[:8] == b"DLPPFMDL"
    proc = dlppf("ppf", "train", "--model", exported_objects / "models" / "obj_000003.ply", "--out",
                 tmp_path / "x.ppf", "--sampling", "-1", check=False)
    assert proc.returncode == 2 and "--sampling" in proc.stderr and not (tmp_path / "x.ppf").exists()


def test_estimate_ppf_on_the_close_split_writes_valid_bop_results(dlppf, small_split, tmp_path):
    targets = small_split / "test_targets_turntable_test_hand200.json"
    out = tmp_path / "ppf.csv"
    dlppf("estimate", "--dataset", small_split, "--split", "test_hand200", "--method", "ppf",
          "--crop", "gt-sphere", "--targets", targets, "--out", out)
    lines = out.read_text().splitlines()
    assert lines[0] == "scene_id,im_id,obj_id,score,R,t,time" and len(lines) == 5
    assert all(float(l.split(",")[6]) > 0 for l in lines[1:])  # times filled in
    dlppf("eval", "--dataset", small_split, "--split", "test_hand200", "--results", out, "--targets", targets,
          "--out", tmp_path / "ppf.json", "--metrics", "add-s,mssd")
    metrics = json.loads((tmp_path / "ppf.json").read_text())["metrics"]
    assert metrics["add-s"]["recall"] >= 0.75  # duck and glue from above at 0.2 m, GT-sphere crop
    proc = dlppf("estimate", "--dataset", small_split, "--split", "test_hand200", "--method", "magic",
                 "--out", tmp_path / "x.csv", check=False)
    assert proc.returncode == 2 and "--method" in proc.stderr and not (tmp_path / "x.csv").exists()

    # Sharded (3 shards over the 4 targets) and merged: the unsharded file's rows, bar the measured times.
    shards = []
    for k in (2, 0, 1):
        shard = tmp_path / f"ppf_{k}.csv"
        dlppf("estimate", "--dataset", small_split, "--split", "test_hand200", "--method", "ppf",
              "--crop", "gt-sphere", "--targets", targets, "--out", shard, "--shard", f"{k}/3")
        assert json.loads((tmp_path / f"ppf_{k}.csv.shard.json").read_text())["shard"] == [k, 3]
        shards.append(shard)
    merged = tmp_path / "merged.csv"
    dlppf("results", "merge", "--out", merged, *shards)
    strip = lambda path: [l.rsplit(",", 1)[0] for l in path.read_text().splitlines()]
    assert strip(merged) == strip(out)
    proc = dlppf("results", "merge", "--out", tmp_path / "bad.csv", shards[0], shards[1], check=False)
    assert proc.returncode == 2 and "shard 1/3 is missing" in proc.stderr and not (tmp_path / "bad.csv").exists()
    proc = dlppf("results", "merge", "--out", tmp_path / "bad.csv", *shards, shards[0], check=False)
    assert proc.returncode == 2 and "given twice" in proc.stderr
    proc = dlppf("estimate", "--dataset", small_split, "--split", "test_hand200", "--out", tmp_path / "x.csv",
                 "--shard", "3/3", check=False)
    assert proc.returncode == 2 and "--shard" in proc.stderr and not (tmp_path / "x.csv").exists()


def test_vis_draws_each_estimate_over_its_image(dlppf, small_split, tmp_path):
    """dlppf vis: one PNG per image with estimates, the image's size; the estimate tinted where its model
    renders, the image dimmed elsewhere, the legend's box dark; bad input one clear error, nothing written."""
    import cv2
    import numpy as np
    gt = tmp_path / "gt.csv"
    dlppf("results", "from-gt", "--dataset", small_split, "--split", "test_hand200", "--out", gt,
          "--translation", "5", "--rotation", "5")
    out = dlppf("vis", "--dataset", small_split, "--split", "test_hand200", "--results", gt,
                "--out", tmp_path / "vis").stdout
    files = sorted((tmp_path / "vis").glob("*.png"))
    assert "dlppf vis: 4 estimates on 4 images" in out and len(files) == 4, out
    assert files[0].name == "test_hand200_000003_000000.png"
    drawn = cv2.imread(str(files[0]))[:, :, ::-1].astype(int)
    plain = cv2.imread(str(small_split / "test_hand200" / "000003" / "rgb" / "000000.png"))[:, :, ::-1].astype(int)
    assert drawn.shape == plain.shape
    mask = cv2.imread(str(small_split / "test_hand200" / "000003" / "mask_visib" / "000000_000000.png"), 0) > 0
    # Inside the object: half the first palette colour (230, 25, 75) over the dimmed image.
    inside = drawn[mask].mean(axis=0)
    assert inside[0] > inside[1] + 40 and inside[0] > inside[2] + 20, inside
    # Far from it (bottom-right corner, outside the legend): the image at 0.6.
    far = (slice(-20, None), slice(-20, None))
    if not mask[far].any():
        assert np.abs(drawn[far] - plain[far] * 0.6).max() <= 2
    assert drawn[6:12, 30:60].mean() < plain[6:12, 30:60].mean() * 0.6 + 60
    bad = tmp_path / "bad.csv"
    bad.write_text("scene_id,im_id,obj_id,score,R,t,time\n42,0,3,1,1 0 0 0 1 0 0 0 1,0 0 300,-1\n")
    p = dlppf("vis", "--dataset", small_split, "--split", "test_hand200", "--results", bad, "--out", tmp_path / "v2",
              check=False)
    assert p.returncode != 0 and "scene 42" in p.stderr and not list((tmp_path / "v2").glob("*.png"))
    p = dlppf("vis", "--dataset", small_split, "--split", "test_hand200", "--results", gt, "--out", tmp_path / "v3",
              "--top-n", "-1", check=False)
    assert p.returncode != 0 and "--top-n" in p.stderr


def write_box_obj(path, sx, sy, sz):
    """A box of sx x sy x sz (in the file's units) centred at the origin as a Wavefront OBJ: 8 vertices,
    12 outward triangles."""
    lines = [f"v {((i & 1) - 0.5) * sx} {((i >> 1 & 1) - 0.5) * sy} {((i >> 2 & 1) - 0.5) * sz}" for i in range(8)]
    faces = [(0, 2, 1), (1, 2, 3), (4, 5, 6), (5, 7, 6), (0, 1, 4), (1, 5, 4), (2, 6, 3), (3, 6, 7), (0, 4, 2),
             (2, 4, 6), (1, 3, 5), (3, 7, 5)]
    path.write_text("\n".join(lines + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]) + "\n")
    return path


def test_objects_import_makes_a_bop_models_folder(dlppf, tmp_path):
    """Your own meshes (OBJ in metres, STL) as BOP models: mm, models_eval resampled, models_info with the
    symmetries found (a box: three half-turns), objects.json; units asked for; bad input writes nothing."""
    import json
    box = write_box_obj(tmp_path / "carton.obj", 0.10, 0.06, 0.04)
    p = dlppf("objects", "import", "--out", tmp_path / "o0", box, check=False)
    assert p.returncode != 0 and "--units" in p.stderr and "carton.obj spans 0.1 x 0.06 x 0.04" in p.stderr, p.stderr
    out = dlppf("objects", "import", "--out", tmp_path / "objs", "--units", "m", "--ids", "12", box).stdout
    assert "| 12 | carton | 100.0 x 60.0 x 40.0 |" in out, out
    info = json.loads((tmp_path / "objs" / "models" / "models_info.json").read_text())["12"]
    assert abs(info["diameter"] - (100 ** 2 + 60 ** 2 + 40 ** 2) ** 0.5) < 0.01
    assert abs(info["size_x"] - 100) < 1e-3 and abs(info["min_z"] + 20) < 1e-3
    assert len(info["symmetries_discrete"]) == 3 and "symmetries_continuous" not in info
    ev = json.loads((tmp_path / "objs" / "models_eval" / "models_info.json").read_text())["12"]
    assert len(ev["symmetries_discrete"]) == 3
    assert (tmp_path / "objs" / "models_eval" / "obj_000012.ply").stat().st_size > 50000  # resampled: ~1 mm spacing
    objs = json.loads((tmp_path / "objs" / "objects.json").read_text())
    assert objs["objects"][0]["name"] == "carton" and objs["units_to_mm"] == 1000
    # The imported objects on the simulated rig (--models), named from objects.json in the reports.
    dlppf("simulate", "turntable", "--models", tmp_path / "objs", "--out", tmp_path / "ds", "--steps", "2",
          "--repeats", "1", "--distances", "0.2", "--quiet")
    dlppf("dataset", "check", "--dataset", tmp_path / "ds", "--split", "test_hand200")
    dlppf("results", "from-gt", "--dataset", tmp_path / "ds", "--split", "test_hand200", "--out", tmp_path / "gt.csv")
    ev = dlppf("eval", "--dataset", tmp_path / "ds", "--split", "test_hand200", "--results", tmp_path / "gt.csv",
               "--out", tmp_path / "ev.json", "--per-object").stdout
    assert "| Metric (%) | carton | Average |" in ev, ev
    p = dlppf("simulate", "turntable", "--models", tmp_path / "nope", "--out", tmp_path / "ds2", check=False)
    assert p.returncode != 0 and "--models" in p.stderr
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nf 1 2 7\n")
    p = dlppf("objects", "import", "--out", tmp_path / "o2", "--units", "m", box, bad, check=False)
    assert p.returncode != 0 and "bad.obj" in p.stderr and "line 3" in p.stderr
    assert not (tmp_path / "o2").exists() and not (tmp_path / "o2.partial").exists()
    p = dlppf("objects", "import", "--out", tmp_path / "objs", "--units", "m", box, check=False)
    assert p.returncode != 0 and "exists already" in p.stderr


def test_grasp_trials_on_imported_objects(dlppf, tmp_path):
    """dlppf grasp --models: a lab's own object in the pick-and-place trials, grasped across its principal
    axes; the table names it and has no paper row beside it; every trial ends in a result or a named cause."""
    import csv
    box = write_box_obj(tmp_path / "carton.obj", 100, 60, 40)
    dlppf("objects", "import", "--out", tmp_path / "objs", "--units", "mm", box)
    out = dlppf("grasp", "--models", tmp_path / "objs", "--objects", "carton", "--trials", "2", "--pile", "1",
                "--images", "0", "--out", tmp_path / "g", "--quiet").stdout
    assert "carton" in out and "/2 picked" in out, out
    table = (tmp_path / "g" / "table6.md").read_text()
    assert "| carton, ours | 2 |" in table and ", paper |" not in table
    rows = list(csv.DictReader((tmp_path / "g" / "trials.csv").open()))
    assert len(rows) == 2
    for r in rows:
        assert r["gripper"] == "2f85"
        assert r["success"] == "1" or r["failure"] in {"not_found", "force_stop", "pose_error", "finger_collision",
                                                       "unreachable", "slipped"}, r
    # Own objects locate by their boxes unless a detector trained on them is named; a folder without a
    # model is refused by name.
    p = dlppf("grasp", "--models", tmp_path / "objs", "--objects", "carton", "--locate", "detector", "--detector",
              tmp_path, "--out", tmp_path / "g2", check=False)
    assert p.returncode != 0 and "compact.json" in p.stderr, p.stderr


def test_sweep_on_imported_objects(dlppf, tmp_path):
    """dlppf sweep --models: the protocol on a models folder's objects (here LM-O's duck imported as one's own),
    the tables naming them from objects.json."""
    from conftest import ROOT, oracle_sweep_config
    duck = ROOT.parent / "shared" / "data" / "lmo" / "models" / "obj_000009.ply"
    if not duck.exists():
        pytest.skip(f"LM-O's models not found at {duck.parent}")
    dlppf("objects", "import", "--out", tmp_path / "objs", "--units", "mm", "--ids", "4", duck)
    cfg = tmp_path / "sweep.json"
    cfg.write_text(json.dumps(oracle_sweep_config(2, 1, 1)))
    dlppf("sweep", "--config", cfg, "--models", tmp_path / "objs", "--out", tmp_path / "sw", "--quiet")
    table = (tmp_path / "sw" / "table3.md").read_text()
    assert "obj_000009" in table, table
    p = dlppf("sweep", "--config", cfg, "--models", tmp_path / "none", "--out", tmp_path / "sw2", check=False)
    assert p.returncode != 0 and "--models" in p.stderr


@pytest.mark.slow
def test_detector_trains_on_imported_objects(dlppf, tmp_path):
    """tools/detector.sh --models: the compact detector's training data and model for one's own objects."""
    import subprocess
    from conftest import ROOT
    box = write_box_obj(tmp_path / "carton.obj", 100, 60, 40)
    dlppf("objects", "import", "--out", tmp_path / "objs", "--units", "mm", "--ids", "3", box)
    p = subprocess.run(["bash", str(ROOT / "tools" / "detector.sh"), "--models", str(tmp_path / "objs"), "--iterations", "3",
                        "--images", "4"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    model = pathlib.Path(p.stdout.strip().splitlines()[-1])
    assert model == tmp_path / "objs" / "detector" / "compact" and (model / "compact.onnx").exists()
    gt = json.loads((tmp_path / "objs" / "detector" / "data" / "train_pbr" / "000000" / "scene_gt.json").read_text())
    assert {g["obj_id"] for insts in gt.values() for g in insts} == {3}
