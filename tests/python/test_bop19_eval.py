"""bop_toolkit's BOP19 pose evaluation, its scripts run unmodified, against `dlppf eval` on a dlppf dataset.

eval_bop19_pose.py computes each error with eval_calc_errors.py and scores it with eval_calc_scores.py, one
subprocess per error and per threshold of correctness. Here those two scripts of
../shared/reference/bop_toolkit run as subprocesses with the arguments eval_bop19_pose.py gives them, its
thresholds and settings read from the script itself. bop_toolkit's dataset_params knows only BOP's datasets:
tools/bop_toolkit/sitecustomize.py (first on PYTHONPATH) registers the dlppf dataset at start-up, without
editing bop_toolkit (docs/bop_toolkit.md). Two results files, each named the BOP way METHOD_DATASET-SPLIT.csv:

- ppf_tt-test-hand1000.csv: `dlppf estimate` on the 1 m eye-in-hand split (LM-O objects, two of them
  symmetric, one occluder per scene, which is a BOP target where visible enough): some targets found, some not;
- noisy_tt-test-top.csv: perturbed GT on the 1280 x 960 top view (MSPD's r = 2), two estimates of different
  scores per target (BOP keeps the best-scored inst_count), some targets without one, one estimate of no
  target and one whose bounding sphere misses the GT's (bop_toolkit's MSSD is then inf).

MSSD and MSPD: bop_toolkit's own errors (equal to dlppf's --bop-errors files) and recalls give dlppf eval's
AR_MSSD and AR_MSPD. VSD needs bop_toolkit's renderer, which does not import on Debian 12's python3: its
errors here are dlppf's (--bop-errors; test_bop_toolkit_oracle.py checks them against bop_toolkit's vsd), scored
by eval_calc_scores.py, so bop_toolkit's matching and recall of them give AR_VSD and the AR.
"""
import ast
import concurrent.futures
import json
import math
import os
import pathlib
import subprocess

import cv2
import numpy as np
import pytest

pytestmark = pytest.mark.slow  # the full tier only (conftest.py)

ROOT = pathlib.Path(__file__).resolve().parents[2]
BOP_TOOLKIT = ROOT.parent / "shared" / "reference" / "bop_toolkit"
SCRIPTS = BOP_TOOLKIT / "scripts"
SITE = ROOT / "tools" / "bop_toolkit"  # the sitecustomize.py that registers dlppf datasets
PYTHON = "/usr/bin/python3"  # Debian's: eval_bop19_pose.py's "python" is linked to it where it runs
DATASET = "tt"  # bop_toolkit takes it from the results file's name: no '_' or '-' in it
OBJECTS = (8, 10, 11)  # driller; eggbox and glue carry LM-O's discrete symmetries

if not (SCRIPTS / "eval_bop19_pose.py").exists():
    pytest.skip(f"bop_toolkit not found at {BOP_TOOLKIT}", allow_module_level=True)


def bop19_settings():
    """eval_bop19_pose.py's own p["errors"], p["max_sym_disc_step"] and p["visib_gt_min"], read from the
    script (its dict literal evaluated with numpy), so that the thresholds are the script's."""
    tree = ast.parse((SCRIPTS / "eval_bop19_pose.py").read_text())
    node = next(n.value for n in tree.body if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "p")
    entries = {k.value: v for k, v in zip(node.keys, node.values) if isinstance(k, ast.Constant)}
    value = lambda key: eval(compile(ast.Expression(entries[key]), "eval_bop19_pose.py", "eval"), {"np": np})
    return {e["type"]: e for e in value("errors")}, value("max_sym_disc_step"), value("visib_gt_min")


ERRORS, MAX_SYM_DISC_STEP, VISIB_GT_MIN = bop19_settings()
VSD_DELTA = 15  # eval_bop19_pose.py's vsd_deltas for every BOP dataset but itodd; dlppf eval's delta


def bop_env(root):
    env = dict(os.environ)
    env.update({"PYTHONPATH": f"{SITE}{os.pathsep}{BOP_TOOLKIT}", "DLPPF_BOP_DATASETS": DATASET,
                "BOP_PATH": str(root / "datasets"), "BOP_RESULTS_PATH": str(root / "results"),
                "BOP_EVAL_PATH": str(root / "eval"), "BOP_NUM_WORKERS": "1",
                "PATH": f"{root / 'bin'}{os.pathsep}{env.get('PATH', '')}"})
    return env


def run_script(root, script, *args):
    proc = subprocess.run([PYTHON, str(SCRIPTS / script), *args], env=bop_env(root), capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, f"{script} {' '.join(args)}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def calc_errors(root, result_filename, targets, error_type):
    """eval_calc_errors.py with the arguments eval_bop19_pose.py builds (calc_errors_cmd)."""
    run_script(root, "eval_calc_errors.py", f"--n_top={ERRORS[error_type]['n_top']}", f"--error_type={error_type}",
               f"--result_filenames={result_filename}", "--renderer_type=vispy",
               f"--results_path={root / 'results'}", f"--eval_path={root / 'eval'}", f"--targets_filename={targets}",
               f"--max_sym_disc_step={MAX_SYM_DISC_STEP}", "--skip_missing=1", "--num_workers=1")


def calc_recalls(root, eval_path, result_name, targets, error_type, error_signs):
    """eval_calc_scores.py once per threshold of correctness, as eval_bop19_pose.py runs it (calc_scores_cmd;
    the error folders of VSD's taus given together), and the recalls in eval_bop19_pose.py's order: error
    signature (VSD's tau) first, then threshold."""
    def score(correct_th):
        run_script(root, "eval_calc_scores.py",
                   "--error_dir_paths=" + ",".join(os.path.join(result_name, s) for s in error_signs),
                   f"--eval_path={eval_path}", f"--targets_filename={targets}", f"--visib_gt_min={VISIB_GT_MIN}",
                   f"--correct_th_{error_type}={','.join(map(str, correct_th))}")

    ths = ERRORS[error_type]["correct_th"]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        list(pool.map(score, ths))
    recalls, counts = [], set()
    for sign in error_signs:
        for th in ths:
            score_sign = "th=" + "-".join(f"{t:.3f}" for t in th) + f"_min-visib={VISIB_GT_MIN:.3f}"
            scores = json.loads((eval_path / result_name / sign / f"scores_{score_sign}.json").read_text())
            recalls.append(scores["recall"])
            counts.add(scores["targets_count"])
    assert len(counts) == 1
    return recalls, counts.pop()


def error_signature(error_type, tau=None):
    """misc.get_error_signature's folder name."""
    sign = f"error={error_type}_ntop={ERRORS[error_type]['n_top']}"
    return sign + (f"_delta={VSD_DELTA:.3f}_tau={tau:.3f}" if error_type == "vsd" else "")


def load_errors(folder):
    """{(scene_id, im_id, obj_id, est_id): record} of an errors folder (eval_calc_errors.py's layout)."""
    out = {}
    for f in sorted(folder.glob("errors_*.json")):
        for rec in json.loads(f.read_text()):
            out[(rec["scene_id"], rec["im_id"], rec["obj_id"], rec["est_id"])] = rec
    return out


def random_rotation(rng, max_deg):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return cv2.Rodrigues(axis * np.deg2rad(rng.uniform(0.0, max_deg)))[0]


def write_noisy_results(ds, split, path, seed=3):
    """Two estimates per target (GT turned by up to 20 deg, moved by up to 0.25 diameter; distinct scores),
    none for every seventh target, one of no target, and one moved by 1.5 diameters; one time per image."""
    rng = np.random.default_rng(seed)
    info = json.loads((ds / "models_eval" / "models_info.json").read_text())
    targets = json.loads((ds / f"test_targets_bop19_{split}.json").read_text())
    rows = ["scene_id,im_id,obj_id,score,R,t,time"]
    fmt = lambda a: " ".join(f"{v:.17g}" for v in np.asarray(a).reshape(-1))
    for k, tg in enumerate(targets):
        if k % 7 == 3:
            continue
        scene = ds / split / f"{tg['scene_id']:06d}"
        gt = json.loads((scene / "scene_gt.json").read_text())[str(tg["im_id"])]
        inst = next(g for g in gt if g["obj_id"] == tg["obj_id"])
        R = np.array(inst["cam_R_m2c"]).reshape(3, 3)
        t = np.array(inst["cam_t_m2c"])
        diameter = info[str(tg["obj_id"])]["diameter"]
        time = 0.5 + 0.01 * tg["im_id"] + 0.001 * tg["scene_id"]
        for _ in range(2):
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            t_e = t + direction * diameter * (1.5 if k == 5 else rng.uniform(0.0, 0.25))
            rows.append(f"{tg['scene_id']},{tg['im_id']},{tg['obj_id']},{rng.uniform(0.1, 1.0):.6f},"
                        f"{fmt(R @ random_rotation(rng, 20.0))},{fmt(t_e)},{time:.3f}")
        if k == 0:  # an object that is no target of this image: BOP ignores it
            other = next(o for o in map(int, info) if o not in [g["obj_id"] for g in gt])
            rows.append(f"{tg['scene_id']},{tg['im_id']},{other},0.9,{fmt(np.eye(3))},0 0 1000,{time:.3f}")
    path.write_text("\n".join(rows) + "\n")


@pytest.fixture(scope="module")
def bop(dlppf, tmp_path_factory):
    """BOP's folders (datasets/tt, results/, eval/), the two results files, dlppf eval's reports and its
    --bop-errors files (eval_dlppf/RESULT_NAME/...), and `python` linked to Debian's python3 in bin/."""
    root = tmp_path_factory.mktemp("bop19")
    ds = root / "datasets" / DATASET
    dlppf("simulate", "turntable", "--object-set", "lmo", "--out", ds, "--objects", ",".join(map(str, OBJECTS)),
          "--steps", "3", "--repeats", "1", "--distances", "1.0", "--occluders", "1", "--quiet")
    (root / "results").mkdir()
    (root / "bin").mkdir()
    (root / "bin" / "python").symlink_to(PYTHON)
    files = {"ppf_tt-test-hand1000.csv": "test_hand1000", "noisy_tt-test-top.csv": "test_top"}
    dlppf("estimate", "--dataset", ds, "--split", "test_hand1000", "--method", "ppf", "--threads", "2", "--quiet",
          "--out", root / "results" / "ppf_tt-test-hand1000.csv")
    write_noisy_results(ds, "test_top", root / "results" / "noisy_tt-test-top.csv")
    reports = {}
    for name, split in files.items():
        result_name = name[:-len(".csv")]
        # dlppf eval's default targets: the split's test_targets_bop19_<split>.json in the dataset root.
        dlppf("eval", "--dataset", ds, "--split", split, "--results", root / "results" / name, "--threads", "2",
              "--out", root / f"{result_name}.json", "--bop-errors", root / "eval_dlppf" / result_name)
        reports[name] = json.loads((root / f"{result_name}.json").read_text())
    return root, ds, files, reports


@pytest.mark.parametrize("result_filename", ["ppf_tt-test-hand1000.csv", "noisy_tt-test-top.csv"])
def test_bop_toolkits_scripts_give_dlppf_evals_ar(bop, result_filename):
    root, ds, files, reports = bop
    split, report = files[result_filename], reports[result_filename]
    result_name = result_filename[:-len(".csv")]
    targets = f"test_targets_bop19_{split}.json"
    # The dataset_params entry the site hook answers with (what docs/bop_toolkit.md lists).
    camera = json.loads((ds / f"camera_{split[len('test_'):]}.json").read_text())
    entry = subprocess.run([PYTHON, "-c", "import json; from bop_toolkit_lib import dataset_params as d; "
                            f"s = d.get_split_params('{root / 'datasets'}', '{DATASET}', 'test', '{split[5:]}'); "
                            f"m = d.get_model_params('{root / 'datasets'}', '{DATASET}', 'eval'); "
                            "print(json.dumps([s['split_path'], s['scene_ids'], s['im_size'], m['obj_ids'], "
                            "m['symmetric_obj_ids']]))"], env=bop_env(root), capture_output=True, text=True)
    assert entry.returncode == 0, entry.stderr
    info = json.loads((ds / "models_eval" / "models_info.json").read_text())  # the targets' and occluders' models
    assert json.loads(entry.stdout) == [str(ds / split), list(OBJECTS), [camera["width"], camera["height"]],
                                        sorted(map(int, info)), [10, 11]]

    ar = {}
    for error_type in ("mssd", "mspd"):
        calc_errors(root, result_filename, targets, error_type)
        sign = error_signature(error_type)
        theirs, ours = load_errors(root / "eval" / result_name / sign), load_errors(root / "eval_dlppf" / result_name / sign)
        # The same estimates (the best-scored inst_count of each target, est_id their index in the file's
        # rows of that image and object), the same GT instances, the same errors.
        assert theirs.keys() == ours.keys(), (error_type, sorted(theirs.keys() ^ ours.keys()))
        for key, rec in theirs.items():
            assert rec["errors"].keys() == ours[key]["errors"].keys() and rec["score"] == ours[key]["score"], key
            for gt_id, (e,) in rec["errors"].items():
                (o,) = ours[key]["errors"][gt_id]
                assert (math.isinf(e) and math.isinf(o)) or abs(e - o) <= 1e-9 * max(abs(e), 1e-12), (key, e, o)
        recalls, n_targets = calc_recalls(root, root / "eval", result_name, targets, error_type, [sign])
        assert n_targets == report["num_targets"]
        mine = report["metrics"][error_type]
        assert np.abs(np.array(recalls) - mine["recall_per_threshold"]).max() <= 1e-12, (recalls, mine)
        ar[error_type] = float(np.mean(recalls))
        assert abs(ar[error_type] - mine["recall"]) <= 1e-6, (error_type, ar[error_type], mine["recall"])

    # VSD: dlppf's errors, bop_toolkit's matching and scores.
    vsd = ERRORS["vsd"]
    signs = [error_signature("vsd", tau) for tau in vsd["vsd_taus"]]
    recalls, n_targets = calc_recalls(root, root / "eval_dlppf", result_name, targets, "vsd", signs)
    assert n_targets == report["num_targets"]
    assert np.abs(np.array(recalls) - report["metrics"]["vsd"]["recall_per_threshold"]).max() <= 1e-12
    ar["vsd"] = float(np.mean(recalls))
    assert abs(ar["vsd"] - report["metrics"]["vsd"]["recall"]) <= 1e-6
    # eval_bop19_pose.py's bop19_average_recall.
    bop_ar = float(np.mean([ar["vsd"], ar["mssd"], ar["mspd"]]))
    assert abs(bop_ar - report["AR"]) <= 1e-6, (bop_ar, report["AR"])
    ours = {t: report["metrics"][t]["recall"] for t in ar} | {"AR": report["AR"]}
    print(f"{result_filename}: {report['num_targets']} targets; bop_toolkit / dlppf eval / difference: "
          + "; ".join(f"{t} {v:.12f} / {ours[t]:.12f} / {v - ours[t]:.1e}" for t, v in (ar | {"AR": bop_ar}).items()))
    # Neither all found nor none: the thresholds and the matching matter (the perturbed file by design).
    assert 0.2 < bop_ar < 0.95 if result_filename.startswith("noisy") else bop_ar > 0.2


def renderer_backends():
    """Which of bop_toolkit's renderer modules import with this python3 (VSD needs one)."""
    code = ("import importlib, json, sys; sys.path.insert(0, sys.argv[1]); ok = []\n"
            "for m in ('renderer_vispy', 'renderer_py', 'renderer_cpp', 'renderer_htt'):\n"
            "    try: importlib.import_module('bop_toolkit_lib.rendering.' + m); ok.append(m)\n"
            "    except Exception: pass\n"
            "print(json.dumps(ok))")
    env = dict(os.environ, DLPPF_BOP_DATASETS=DATASET, PYTHONPATH=f"{SITE}{os.pathsep}{BOP_TOOLKIT}")
    proc = subprocess.run([PYTHON, "-c", code, str(BOP_TOOLKIT)], env=env, capture_output=True, text=True)
    return json.loads(proc.stdout)


def test_eval_bop19_pose_runs_until_vsd_needs_a_renderer(bop):
    """eval_bop19_pose.py itself, unmodified, on the dlppf results file: it parses the name, loads and checks
    the results (one time per image) and starts VSD, its first error, whose renderer does not import here."""
    root = bop[0]
    if renderer_backends():
        pytest.skip(f"a renderer imports ({renderer_backends()}): VSD may run (add '{DATASET}': 15 to "
                    "eval_bop19_pose.py's vsd_deltas)")
    proc = subprocess.run([PYTHON, str(SCRIPTS / "eval_bop19_pose.py"), "--result_filenames=ppf_tt-test-hand1000.csv",
                           f"--results_path={root / 'results'}", f"--eval_path={root / 'eval19'}",
                           "--targets_filename=test_targets_bop19_test_hand1000.json", "--num_workers=1"],
                          env=bop_env(root), capture_output=True, text=True, timeout=300)
    log = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "Calculation of pose errors failed." in log, log[-3000:]
    assert "--error_type=vsd" in log and "Initializing renderer..." in log and "No module named" in log, log[-3000:]


def test_targets_files_are_per_split(bop):
    """dlppf writes test_targets_bop19_<split>.json per split (pass it as --targets_filename) and BOP's default
    test_targets_bop19.json only when every split has the same targets: the splits share scene and image ids (a
    scene is a target object, an image a turntable step), so targets keyed (scene_id, im_id, obj_id) in one file
    cannot tell splits apart whose visible instances differ (here the occluders)."""
    ds = bop[1]
    splits = sorted(p.name for p in ds.iterdir() if p.is_dir() and p.name.startswith("test_"))
    assert splits == ["test_hand1000", "test_top"]
    keys = {}
    for split in splits:
        targets = json.loads((ds / f"test_targets_bop19_{split}.json").read_text())
        keys[split] = {(t["scene_id"], t["im_id"], t["obj_id"]): t["inst_count"] for t in targets}
        assert {t["scene_id"] for t in targets} == set(OBJECTS)
    assert keys["test_hand1000"].keys() & keys["test_top"].keys()
    default = ds / "test_targets_bop19.json"
    if keys["test_hand1000"] == keys["test_top"]:
        assert {(t["scene_id"], t["im_id"], t["obj_id"]): t["inst_count"]
                for t in json.loads(default.read_text())} == keys["test_top"]
    else:
        assert not default.exists()
    for split in splits:  # the same (scene_id, im_id) names another image in each split
        assert (ds / split / f"{OBJECTS[0]:06d}" / "depth" / "000000.png").exists()
