"""The dlppf command line: help texts, the catalogue table, and bad input handled as one clear error."""
import os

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
    for split in ("test_top", "test_hand_850", "test_hand_200"):
        assert sorted(p.name for p in (out / split).iterdir()) == ["000003", "000005"]
        assert len(list((out / split / "000003" / "rgb").iterdir())) == 2
    assert (out / "rig.json").exists() and not (tmp_path / "tt.partial").exists()
    check = dlppf("dataset", "check", "--dataset", out, "--split", "test_hand_200").stdout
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
