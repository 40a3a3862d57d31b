"""dlppf eval's per-estimate errors against bop_toolkit's own pose_error functions, as published.

bop_toolkit is imported from ../shared/reference/bop_toolkit (never copied into the repository). The data
carries what real BOP data has and dlppf's own clean data does not: LM-O's real scans, models_eval and
models_info (its symmetries_discrete are not exactly orthonormal either), GT rotations that are not
orthonormal (scaled by 1.001 and sheared, as LM-O's annotations are to 1e-3), and estimates whose R is a
rotation only to 1e-4 (what a results file may hold). Every error of every estimate is compared: re, te,
ADD, ADD-S (adi), MSSD, MSPD within 1e-9 relative; VSD within 1e-3, with bop_toolkit's vsd fed by an
independent rasterizer that samples pixel centres (i + 0.5, j + 0.5) as bop_toolkit's OpenGL renderers do.
"""
import json
import pathlib
import sys
import types

import cv2
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BOP_TOOLKIT = ROOT.parent / "shared" / "reference" / "bop_toolkit"
sys.path.insert(0, str(BOP_TOOLKIT))
pose_error = pytest.importorskip("bop_toolkit_lib.pose_error")
misc = pytest.importorskip("bop_toolkit_lib.misc")
# inout imports imageio's v2 API and pypng for its image readers, which Debian 12 lacks (its imageio is older);
# the functions used here (save_json, load_json) need neither, so empty stand-ins satisfy the imports.
for _name in ("png", "imageio", "imageio.v2"):
    sys.modules.setdefault(_name, types.ModuleType(_name))
sys.modules["imageio"].v2 = sys.modules["imageio.v2"]
inout = pytest.importorskip("bop_toolkit_lib.inout")

OBJECTS = (8, 10, 11)  # driller; eggbox and glue carry LM-O's discrete symmetries
SPLIT = "test_hand200"
TAUS = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5]


def read_ply_vertices_faces(path):
    """x y z (float) and triangle faces of a binary little-endian PLY with only those properties (LM-O's
    models_eval), read as bop_toolkit's load_ply does (float64 copies of the float32 values)."""
    data = pathlib.Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    n_v = next(int(l.split()[-1]) for l in header if l.startswith("element vertex"))
    n_f = next(int(l.split()[-1]) for l in header if l.startswith("element face"))
    props = [l.split()[-1] for l in header if l.startswith("property ") and "list" not in l]
    assert props == ["x", "y", "z"], props
    verts = np.frombuffer(data, dtype="<f4", count=3 * n_v, offset=end).reshape(n_v, 3).astype(np.float64)
    faces = np.frombuffer(data, dtype=np.dtype([("n", "u1"), ("i", "<i4", 3)]), count=n_f, offset=end + 12 * n_v)
    assert (faces["n"] == 3).all()
    return verts, faces["i"].astype(np.int64)


class PixelCentreRasterizer:
    """bop_toolkit's Renderer interface (render_object -> {"depth"}), written independently of dlppf:
    each triangle is rasterized at the pixel centres (i + 0.5, j + 0.5) with perspective-correct depth
    (1/Z interpolated linearly in the image), nearest surface kept. The model-view transform is applied as
    given (R p + t), as OpenGL applies it, so a non-orthonormal R renders a slightly scaled model."""

    def __init__(self, width, height, meshes):
        self.width, self.height, self.meshes = width, height, meshes

    def render_object(self, obj_id, R, t, fx, fy, cx, cy):
        verts, faces = self.meshes[obj_id]
        cam = verts @ np.asarray(R).T + np.asarray(t).reshape(1, 3)
        z = cam[:, 2]
        x = fx * cam[:, 0] / z + cx
        y = fy * cam[:, 1] / z + cy
        depth = np.full((self.height, self.width), np.inf)
        tx, ty, tz = x[faces], y[faces], z[faces]  # (n, 3)
        # Pixel columns i whose centre i + 0.5 can fall in the triangle: ceil(min - 0.5) .. floor(max - 0.5).
        i0 = np.clip(np.ceil(tx.min(1) - 0.5), 0, self.width).astype(int)
        i1 = np.clip(np.floor(tx.max(1) - 0.5), -1, self.width - 1).astype(int)
        j0 = np.clip(np.ceil(ty.min(1) - 0.5), 0, self.height).astype(int)
        j1 = np.clip(np.floor(ty.max(1) - 0.5), -1, self.height - 1).astype(int)
        span = np.maximum(i1 - i0 + 1, j1 - j0 + 1)
        keep = (tz.min(1) > 0) & (i1 >= i0) & (j1 >= j0)
        for size in (1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024):
            sel = np.nonzero(keep & (span <= size) & (span > size // 2))[0]
            if sel.size == 0:
                continue
            off = np.arange(size)
            pi = i0[sel, None, None] + off[None, None, :]  # (n, 1, size)
            pj = j0[sel, None, None] + off[None, :, None]  # (n, size, 1)
            px, py = pi + 0.5, pj + 0.5
            ax, ay = tx[sel, 0, None, None], ty[sel, 0, None, None]
            bx, by = tx[sel, 1, None, None], ty[sel, 1, None, None]
            qx, qy = tx[sel, 2, None, None], ty[sel, 2, None, None]
            area = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
            with np.errstate(divide="ignore", invalid="ignore"):
                w0 = ((bx - px) * (qy - py) - (by - py) * (qx - px)) / area
                w1 = ((qx - px) * (ay - py) - (qy - py) * (ax - px)) / area
            w2 = 1.0 - w0 - w1
            inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0) & (area != 0)
            inside &= (pi <= i1[sel, None, None]) & (pj <= j1[sel, None, None])
            inv_z = w0 / tz[sel, 0, None, None] + w1 / tz[sel, 1, None, None] + w2 / tz[sel, 2, None, None]
            zz = np.where(inside, 1.0 / np.where(inside, inv_z, 1.0), np.inf)
            ii = np.broadcast_to(pi, zz.shape)[inside]
            jj = np.broadcast_to(pj, zz.shape)[inside]
            np.minimum.at(depth, (jj, ii), zz[inside])
        depth[np.isinf(depth)] = 0.0
        return {"depth": depth}


def random_rotation(rng, max_deg):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = np.deg2rad(rng.uniform(0.3, max_deg))
    return cv2.Rodrigues(axis * angle)[0]


@pytest.fixture(scope="module")
def quirky_split(dlppf, tmp_path_factory):
    """A simulated split of three LM-O objects whose GT rotations were made non-orthonormal afterwards, and
    a results file of perturbed estimates (some of them rotations only to 1e-4)."""
    out = tmp_path_factory.mktemp("oracle") / "ds"
    dlppf("simulate", "turntable", "--object-set", "lmo", "--out", out, "--objects", ",".join(map(str, OBJECTS)),
          "--steps", "3", "--repeats", "1", "--distances", "0.2", "--quiet")
    rng = np.random.default_rng(7)
    rows = ["scene_id,im_id,obj_id,score,R,t,time"]
    for gt_path in sorted((out / SPLIT).glob("*/scene_gt.json")):
        scene_id = int(gt_path.parent.name)
        gt = json.loads(gt_path.read_text())
        for im_id, instances in gt.items():
            for inst in instances:
                R = np.array(inst["cam_R_m2c"]).reshape(3, 3)
                t = np.array(inst["cam_t_m2c"])
                # An LM-O-like annotation: singular values 1.001 and 0.9995, a small shear.
                shear = np.eye(3) + np.array([[0, 4e-4, 0], [0, 0, -3e-4], [2e-4, 0, 0]])
                inst["cam_R_m2c"] = (1.001 * R @ shear).reshape(-1).tolist()
                R_est = R @ random_rotation(rng, 6.0)
                if rng.uniform() < 0.5:
                    R_est = R_est @ (np.eye(3) + 5e-5 * rng.normal(size=(3, 3)))
                t_est = t + rng.normal(scale=8.0, size=3)
                rows.append(f"{scene_id},{im_id},{inst['obj_id']},1.0,"
                            + " ".join(f"{v:.17g}" for v in R_est.reshape(-1)) + ","
                            + " ".join(f"{v:.17g}" for v in t_est) + ",-1")
        gt_path.write_text(json.dumps(gt, indent=1))
    results = out.parent / "est.csv"
    results.write_text("\n".join(rows) + "\n")
    return out, results


def test_every_error_equals_bop_toolkits(dlppf, quirky_split, tmp_path):
    ds, results = quirky_split
    errors_dir = tmp_path / "errors"
    dlppf("eval", "--dataset", ds, "--split", SPLIT, "--results", results, "--out", tmp_path / "r.json",
          "--bop-errors", errors_dir)
    samples = json.loads((tmp_path / "r.json").read_text())["samples"]
    # The errors files: bop_toolkit's own load_json / save_json round trip gives the same bytes, and every
    # record is bop_toolkit's eval_calc_errors record, keyed as it keys them.
    folders = sorted(p.name for p in errors_dir.iterdir())
    assert folders == sorted(["error=add_ntop=-1", "error=adi_ntop=-1", "error=mspd_ntop=-1", "error=mssd_ntop=-1",
                              "error=re_ntop=-1", "error=rete_ntop=-1", "error=te_ntop=-1"]
                             + [misc.get_error_signature("vsd", -1, vsd_delta=15, vsd_tau=t) for t in np.arange(0.05, 0.51, 0.05)])
    bop_files = {}
    for f in sorted(errors_dir.glob("*/errors_*.json")):
        again = tmp_path / "again.json"
        inout.save_json(again, inout.load_json(f, keys_to_int=True))
        assert again.read_bytes() == f.read_bytes(), f
        for rec in inout.load_json(f, keys_to_int=True):
            assert set(rec) == {"im_id", "obj_id", "est_id", "score", "errors", "scene_id", "gt_visib_fracts"}
            bop_files[(f.parent.name, rec["scene_id"], rec["im_id"], rec["obj_id"])] = rec
    ests = {}
    for line in results.read_text().splitlines()[1:]:
        f = line.split(",")
        ests[(int(f[0]), int(f[1]), int(f[2]))] = (np.array(f[4].split(), float).reshape(3, 3),
                                                   np.array(f[5].split(), float).reshape(3, 1))
    info = json.loads((ds / "models_eval" / "models_info.json").read_text())
    meshes = {o: read_ply_vertices_faces(ds / "models_eval" / f"obj_{o:06d}.ply") for o in OBJECTS}
    syms = {o: misc.get_symmetry_transformations(info[str(o)], max_sym_disc_step=0.01) for o in OBJECTS}
    assert len(syms[10]) > 1 and len(syms[11]) > 1 and len(syms[8]) == 1
    assert len(samples) == len(ests) >= 9
    worst = {}
    vsd_worst = transpose_gap = 0.0
    for s in samples:
        key = (s["scene_id"], s["im_id"], s["obj_id"])
        R_e, t_e = ests[key]
        scene = ds / SPLIT / f"{s['scene_id']:06d}"
        gt = json.loads((scene / "scene_gt.json").read_text())[str(s["im_id"])][s["gt_index"]]
        cam = json.loads((scene / "scene_camera.json").read_text())[str(s["im_id"])]
        R_g = np.array(gt["cam_R_m2c"]).reshape(3, 3)
        t_g = np.array(gt["cam_t_m2c"]).reshape(3, 1)
        K = np.array(cam["cam_K"]).reshape(3, 3)
        pts = meshes[s["obj_id"]][0]
        ours_theirs = {
            "re_deg": pose_error.re(R_e, R_g),
            "te_mm": pose_error.te(t_e, t_g),
            "add": pose_error.add(R_e, t_e, R_g, t_g, pts),
            "adds": pose_error.adi(R_e, t_e, R_g, t_g, pts),
            "mssd": pose_error.mssd(R_e, t_e, R_g, t_g, pts, syms[s["obj_id"]]),
            "mspd": pose_error.mspd(R_e, t_e, R_g, t_g, K, pts, syms[s["obj_id"]]),
        }
        for name, theirs in ours_theirs.items():
            rel = abs(s[name] - theirs) / max(abs(theirs), 1e-12)
            worst[name] = max(worst.get(name, 0.0), rel)
            assert rel <= 1e-9, (key, name, s[name], theirs)
            folder = {"re_deg": "re", "te_mm": "te", "adds": "adi"}.get(name, name)
            rec = bop_files[(f"error={folder}_ntop=-1",) + key]
            assert rec["est_id"] == 0 and rec["score"] == 1.0 and list(rec["errors"]) == [s["gt_index"]]
            assert abs(rec["errors"][s["gt_index"]][0] - theirs) <= 1e-9 * max(abs(theirs), 1e-12), (folder, key)
        # The quirk matters: with R_gt's transpose instead of its inverse, re would differ by degrees.
        cos_t = np.clip(0.5 * (np.trace(R_e @ R_g.T) - 1.0), -1.0, 1.0)
        transpose_gap = max(transpose_gap, abs(np.degrees(np.arccos(cos_t)) - ours_theirs["re_deg"]))
        depth = cv2.imread(str(scene / "depth" / f"{s['im_id']:06d}.png"), cv2.IMREAD_ANYDEPTH)
        depth = depth.astype(np.float64) * cam["depth_scale"]
        renderer = PixelCentreRasterizer(depth.shape[1], depth.shape[0], meshes)
        vsd = pose_error.vsd(R_e, t_e, R_g, t_g, depth, K, 15.0, TAUS, True, info[str(s["obj_id"])]["diameter"],
                             renderer, s["obj_id"], "step")
        diff = np.abs(np.array(s["vsd"]) - np.array(vsd)).max()
        for k, tau in enumerate(np.arange(0.05, 0.51, 0.05)):
            rec = bop_files[(misc.get_error_signature("vsd", -1, vsd_delta=15, vsd_tau=tau),) + key]
            assert rec["errors"][s["gt_index"]] == [s["vsd"][k]]
        vsd_worst = max(vsd_worst, diff)
        assert diff <= 1e-3, (key, s["vsd"], vsd)
    print("largest relative differences:", worst, "VSD:", vsd_worst, "re with the transpose:", transpose_gap)
    assert transpose_gap > 0.5


def test_rotation_error_uses_the_inverse_on_scaled_gt():
    """The hand-computed case of the issue: R_gt = 1.001 R, R_est = R gives arccos((3 / 1.001 - 1) / 2)."""
    R = cv2.Rodrigues(np.array([0.3, -0.2, 0.9]))[0]
    expected = np.degrees(np.arccos(0.5 * (3 / 1.001 - 1)))
    assert pose_error.re(R, 1.001 * R) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(3.137, abs=1e-3)


GOOD_ROW = "2,96,6,0.5,1 0 0 0 1 0 0 0 1,1 2 3,{time}"


@pytest.mark.parametrize("name,body,passes", [
    ("ppf_tt-test-hand200.csv", [GOOD_ROW.format(time=1.5), GOOD_ROW.format(time=1.5)], True),
    ("ppf_tt-test-top_run2.csv", [GOOD_ROW.format(time=-1)], True),
    ("ppf_tt-test-hand_200.csv", [GOOD_ROW.format(time=1.5)], True),  # parses, with split type "hand"
    ("ppf_tt-test-top.csv", [], False),  # empty
    ("ppf_tt-test-top.csv", [GOOD_ROW.format(time=1.5), GOOD_ROW.format(time=1.6)], False),  # two times
    ("ppf_tt-test-top.csv", ["2,96,6,0.5,1 0 0 0 1 0 0 0 1,1 2 3"], False),  # 6 fields
])
def test_results_check_agrees_with_bop_toolkits_check_and_name_parser(dlppf, tmp_path, name, body, passes):
    path = tmp_path / name
    path.write_text("\n".join(["scene_id,im_id,obj_id,score,R,t,time"] + body))
    bop_passed, _ = inout.check_bop_results(str(path), version="bop19")
    proc = dlppf("results", "check", path, check=False)
    assert bop_passed == passes and (proc.returncode == 0) == passes, (proc.stdout, proc.stderr)
    if not passes:
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        return
    _, method, dataset, split, split_type, _ = inout.parse_result_filename(str(path))
    assert (f"name: method '{method}', dataset '{dataset}', split '{split}', "
            f"split type '{split_type or '(none)'}'") in proc.stdout, proc.stdout


def test_gt_info_equals_bop_toolkits_calc_gt_info(dlppf, quirky_split, tmp_path):
    """`dlppf dataset gt-info` against calc_gt_info.py's computation, step by step with bop_toolkit's own
    functions (depth_im_to_dist_im_fast, estimate_visib_mask_gt, calc_2d_bbox) and the independent
    pixel-centre rasterizer on the 3x canvas, on GT rotations that are not orthonormal."""
    import shutil
    visibility = pytest.importorskip("bop_toolkit_lib.visibility")
    ds = tmp_path / "ds"
    shutil.copytree(quirky_split[0], ds)
    # Both sides render the same meshes: models/ gets models_eval's (the reader here takes x y z + faces).
    shutil.rmtree(ds / "models")
    shutil.copytree(ds / "models_eval", ds / "models")
    for scene in (ds / SPLIT).iterdir():
        (scene / "scene_gt_info.json").unlink()
        shutil.rmtree(scene / "mask")
        shutil.rmtree(scene / "mask_visib")
    dlppf("dataset", "gt-info", "--dataset", ds, "--split", SPLIT)
    meshes = {o: read_ply_vertices_faces(ds / "models" / f"obj_{o:06d}.ply") for o in OBJECTS}
    compared = 0
    for scene in sorted((ds / SPLIT).iterdir()):
        gts = json.loads((scene / "scene_gt.json").read_text())
        cams = json.loads((scene / "scene_camera.json").read_text())
        ours = json.loads((scene / "scene_gt_info.json").read_text())
        for im_id, instances in gts.items():
            cam = cams[im_id]
            depth = cv2.imread(str(scene / "depth" / f"{int(im_id):06d}.png"), cv2.IMREAD_ANYDEPTH)
            depth = depth.astype(np.float64) * cam["depth_scale"]
            H, W = depth.shape
            K = np.array(cam["cam_K"]).reshape(3, 3)
            ren = PixelCentreRasterizer(3 * W, 3 * H, meshes)
            for gt_id, g in enumerate(instances):
                large = ren.render_object(g["obj_id"], np.array(g["cam_R_m2c"]).reshape(3, 3), g["cam_t_m2c"],
                                          K[0, 0], K[1, 1], K[0, 2] + W, K[1, 2] + H)["depth"]
                depth_gt = large[H:2 * H, W:2 * W]
                dist_gt = misc.depth_im_to_dist_im_fast(depth_gt, K)
                dist_im = misc.depth_im_to_dist_im_fast(depth, K)
                visib = visibility.estimate_visib_mask_gt(dist_im, dist_gt, 15, visib_mode="bop19")
                px_all, px_visib = int((large > 0).sum()), int(visib.sum())
                px_valid = int((dist_im[dist_gt > 0] > 0).sum())
                ys, xs = (large > 0).nonzero()
                bbox = misc.calc_2d_bbox(xs - W, ys - H, (W, H)) if px_visib > 0 else [-1] * 4
                ys, xs = visib.nonzero()
                bbox_visib = misc.calc_2d_bbox(xs, ys, (W, H)) if px_visib > 0 else [-1] * 4
                a = ours[im_id][gt_id]
                # The two rasterizers may disagree on pixel centres that lie on a triangle's edge.
                for name, theirs in (("px_count_all", px_all), ("px_count_valid", px_valid),
                                     ("px_count_visib", px_visib)):
                    assert abs(a[name] - theirs) <= 2 + 0.002 * theirs, (scene.name, im_id, gt_id, name, a, theirs)
                assert abs(a["visib_fract"] - px_visib / max(px_all, 1)) <= 0.002, (a, px_visib, px_all)
                assert np.abs(np.array(a["bbox_obj"]) - bbox).max() <= 1, (a, bbox)
                assert np.abs(np.array(a["bbox_visib"]) - bbox_visib).max() <= 1, (a, bbox_visib)
                mask = cv2.imread(str(scene / "mask_visib" / f"{int(im_id):06d}_{gt_id:06d}.png"), cv2.IMREAD_UNCHANGED)
                assert set(np.unique(mask)) <= {0, 255}
                m = mask > 0
                assert (m ^ visib).sum() <= 2 + 0.002 * visib.sum(), (scene.name, im_id, gt_id)
                compared += 1
    assert compared >= 9


def test_every_split_dlppf_writes_survives_bop_toolkits_result_names(dlppf, quirky_split, tmp_path):
    """eval_bop19_pose.py takes the split from the results file's name: for every split of a dlppf dataset,
    the name METHOD_DATASET-SPLIT-TYPE.csv parses back to that split's folder (dataset_params joins split
    and type with '_')."""
    ds = quirky_split[0]
    splits = sorted(p.name for p in ds.iterdir() if p.is_dir() and any(q.name.isdigit() for q in p.iterdir()))
    assert "test_top" in splits and SPLIT in splits
    for split in splits:
        name = "ppf_tt-" + split.replace("_", "-", 1) + ".csv"
        _, method, dataset, bop_split, split_type, ext = inout.parse_result_filename(name)
        assert (method, dataset, ext) == ("ppf", "tt", "csv")
        assert bop_split + ("_" + split_type if split_type else "") == split, (name, bop_split, split_type)
