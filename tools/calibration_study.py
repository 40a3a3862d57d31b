#!/usr/bin/python3
"""Is each calibration's 1-sigma honest? The simulated rig's calibration over many seeds.

For each seed: `dlppf simulate calibration --seed S` (the same true rig, new noise), `dlppf calibrate all`,
then every calibrated quantity's error against truth.json, normalised by the covariance the result file
states (calibration.h's error-vector conventions, re-implemented here independently with numpy):

  z = d_i / sigma_i per component (should be N(0, 1): RMS 1, 95 % within 2), and
  m2 = d^T C^-1 d per quantity (should be chi-square with k = its dimension: 95 % below its 95th percentile).

With --gt, each seed's calibration also drives a short `simulate turntable --calibration` (one object, the
0.2 m eye-in-hand view and the top view), and each GT pose's error (scene_gt_error.json's truth) is normalised
by its stated covariance (scene_gt_cov.json).

usage: calibration_study.py [--seeds 20] [--first 1] [--gt] [--work DIR] [--out reports/calibration_study.md]
"""
import argparse
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
DLPPF = ROOT / "build" / "bin" / "dlppf"
# chi-square 95th percentiles by degrees of freedom.
CHI2_95 = {1: 3.841, 2: 5.991, 3: 7.815, 5: 11.070, 6: 12.592}


def pose(a):
    return np.array(a, dtype=float).reshape(4, 4)


def log_rotation(R):
    """The rotation vector of R (rad)."""
    c = max(-1.0, min(1.0, (np.trace(R) - 1) / 2))
    angle = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-12:
        return w / 2
    return w * angle / (2 * math.sin(angle))


def pose_difference(T_true, T_est):
    """(omega, dt): R_true = Exp(omega) R_est, t_true = t_est + dt."""
    return np.concatenate([log_rotation(T_true[:3, :3] @ T_est[:3, :3].T), T_true[:3, 3] - T_est[:3, 3]])


def turntable_difference(T_true, off_true, T_est, off_est):
    """(dc, alpha, beta, doffset): the axis's turn about the estimated table frame's x and y axes."""
    a, b = T_est[:3, 2], T_true[:3, 2]
    v = np.cross(a, b)
    n = np.linalg.norm(v)
    omega = v / n * math.atan2(n, a @ b) if n > 0 else np.zeros(3)
    d_off = math.remainder(off_true - off_est, 2 * math.pi)
    return np.concatenate([T_true[:3, 3] - T_est[:3, 3], [omega @ T_est[:3, 0], omega @ T_est[:3, 1]], [d_off]])


def run(args, log):
    r = subprocess.run([str(DLPPF)] + args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit("calibration_study: dlppf %s failed:\n%s" % (" ".join(args), r.stdout[-2000:]))
    log.write(r.stdout)


class Tally:
    """Normalised errors of one quantity over the seeds."""

    def __init__(self, name, labels):
        self.name, self.labels = name, labels
        self.z, self.m2 = [], []

    def add(self, d, C):
        d, C = np.asarray(d, float), np.asarray(C, float)
        sigma = np.sqrt(np.maximum(np.diag(C), 0))
        if np.any(sigma <= 0):
            raise SystemExit("calibration_study: %s has a zero sigma (a result file without covariances?)" % self.name)
        self.z.append(d / sigma)
        self.m2.append(float(d @ np.linalg.solve(C, d)))

    def row(self):
        z = np.array(self.z)
        k = z.shape[1]
        within = np.mean(np.abs(z) <= 2.0) * 100
        rms = math.sqrt(np.mean(z ** 2))
        worst = np.max(np.abs(z))
        chi = np.mean(np.array(self.m2) <= CHI2_95[k]) * 100
        per = ", ".join("%s %.2f" % (l, math.sqrt(np.mean(z[:, i] ** 2))) for i, l in enumerate(self.labels))
        return "| %s | %d | %.2f | %.1f | %.2f | %.1f | %s |" % (self.name, k, rms, within, worst, chi, per)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--gt", action="store_true", help="also the GT poses' covariances (simulate turntable --calibration)")
    ap.add_argument("--work", default=str(ROOT / "out" / "calibration_study"))
    ap.add_argument("--reuse", action="store_true", help="score the seeds already under --work (no dlppf runs)")
    ap.add_argument("--out", default=str(ROOT / "reports" / "calibration_study.md"))
    a = ap.parse_args()
    if a.seeds < 2:
        sys.exit("calibration_study: --seeds must be at least 2")
    work = pathlib.Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    log = open(work / "log.txt", "w")
    pose_labels = ["wx", "wy", "wz", "tx", "ty", "tz"]
    tt_labels = ["cx", "cy", "cz", "alpha", "beta", "offset"]
    tallies = {
        "tip": Tally("TCP t_flange_tip", ["x", "y", "z"]),
        "tt": Tally("turntable (touches)", tt_labels),
        "tb": Tally("turntable (board on the disc)", tt_labels[:5]),
        "he": Tally("hand-eye T_flange_cam", pose_labels),
        "top": Tally("top camera T_base_cam", pose_labels),
        "pl": Tally("placement T_table_obj", pose_labels),
    }
    gt = {"hand": Tally("GT pose, eye-in-hand 0.2 m", pose_labels), "top": Tally("GT pose, top view", pose_labels)}
    for seed in range(a.first, a.first + a.seeds):
        sim, res = work / ("sim_%d" % seed), work / ("res_%d" % seed)
        if not a.reuse:
            for d in (sim, res):
                shutil.rmtree(d, ignore_errors=True)
            run(["simulate", "calibration", "--out", str(sim), "--seed", str(seed)], log)
            run(["calibrate", "all", "--input", str(sim), "--out", str(res)], log)
        truth = json.load(open(sim / "truth.json"))
        R = {k: json.load(open(res / (k + "_result.json")))
             for k in ("pivot", "turntable", "turntable_board", "hand_eye", "top_camera", "placement")}
        cov = lambda r, n: np.array(r["covariance"], float).reshape(n, n)
        tallies["tip"].add(np.array(truth["t_flange_tip_mm"]) - np.array(R["pivot"]["t_flange_tip_mm"]),
                           np.array(R["pivot"]["covariance_t_flange_tip_mm2"]).reshape(3, 3))
        T_table, off = pose(truth["T_base_table"]), math.radians(truth["encoder_offset_deg"])
        tt = R["turntable"]
        tallies["tt"].add(turntable_difference(T_table, off, pose(tt["T_base_table"]), math.radians(tt["encoder_offset_deg"])),
                          cov(tt, 6))
        tb = R["turntable_board"]
        tallies["tb"].add(turntable_difference(T_table, 0.0, pose(tb["T_base_table"]), 0.0)[:5], cov(tb, 6)[:5, :5])
        tallies["he"].add(pose_difference(pose(truth["T_flange_cam"]), pose(R["hand_eye"]["T_flange_cam"])), cov(R["hand_eye"], 6))
        tallies["top"].add(pose_difference(pose(truth["T_base_cam_top"]), pose(R["top_camera"]["T_base_cam"])),
                           cov(R["top_camera"], 6))
        tallies["pl"].add(pose_difference(pose(truth["T_table_obj"]), pose(R["placement"]["T_table_obj"])), cov(R["placement"], 6))
        if a.gt:
            ds = work / ("gt_%d" % seed)
            if not a.reuse:
                shutil.rmtree(ds, ignore_errors=True)
                run(["simulate", "turntable", "--out", str(ds), "--objects", "2", "--steps", "3", "--step-deg", "120",
                     "--repeats", "1", "--distances", "0.2", "--seed", str(seed), "--no-masks", "--placement-noise",
                     "2,2", "--calibration", str(res)], log)
            for split, key in (("test_hand200", "hand"), ("test_top", "top")):
                for scene in sorted((ds / split).iterdir()):
                    true_gt = json.load(open(scene / "scene_gt_true.json"))
                    est_gt = json.load(open(scene / "scene_gt.json"))
                    gt_cov = json.load(open(scene / "scene_gt_cov.json"))
                    for im, insts in est_gt.items():
                        for k, e in enumerate(insts):
                            t = true_gt[im][k]
                            def T(g):
                                M = np.eye(4)
                                M[:3, :3] = np.array(g["cam_R_m2c"]).reshape(3, 3)
                                M[:3, 3] = g["cam_t_m2c"]
                                return M
                            gt[key].add(pose_difference(T(t), T(e)), np.array(gt_cov[im][k]["cov"]).reshape(6, 6))
        print("seed %d done" % seed, flush=True)
    rows = [t.row() for t in tallies.values()] + ([t.row() for t in gt.values()] if a.gt else [])
    md = ["# Are the calibration's 1-sigmas honest?", "",
          "Command: `/usr/bin/python3 tools/calibration_study.py --seeds %d --first %d%s` (the simulated rig: the same true "
          "transforms, new measurement noise per seed)." % (a.seeds, a.first, " --gt" if a.gt else ""), "",
          "Each quantity's error against the simulator's truth, normalised by the covariance its result file states "
          "(z = error / 1-sigma per component, calibration.h's error vectors). Honest sigmas give z of RMS 1 with 95 %% "
          "within 2; with %d seeds, a fraction of 95 %% has a binomial 1-sigma of %.1f points for one component (less when a quantity's components are pooled, though they are not independent). "
          "The Mahalanobis column (d^T C^-1 d below the chi-square 95th percentile) also tests the covariance's shape: a "
          "covariance estimated from about 15 views (hand-eye, top camera) is itself noisy in 6 dimensions, which "
          "lowers that fraction even when every component is honest." % (a.seeds, math.sqrt(95 * 5 / (a.seeds * 1.0))), "",
          "| quantity | dim | z RMS | % of z within 2 | largest abs(z) | % Mahalanobis within chi2 95 % | z RMS per component |",
          "|---|---:|---:|---:|---:|---:|---|"] + rows
    if a.gt:
        md += ["", "The GT poses (%d seeds x 3 turntable steps per split) share their seed's calibration, so they are "
               "not independent within a seed." % a.seeds]
    md += ["", "## What the covariances model",
           "",
           "- Each solver's own part is a cluster jackknife (CR3) with one cluster per view (hand-eye, top camera, board "
           "on the disc, placement) or per turntable reading (the touches): the corners or points of one view share "
           "its robot pose error, the touches at one reading the disc's angle error. The classical covariance counted "
           "each of them as independent.",
           "- Each calibration carries what it inherits: the tool tip's covariance into the touches' turntable "
           "(re-solved at +-1 sigma of the tip), the top camera's into the board on the disc, the hand-eye's and the "
           "turntable's into the placement (implicit differentiation of its normal equations, `d_upstream` in its "
           "result file), and all of them, with the robot's repeatability, into each GT pose (scene_gt_cov.json).",
           "- The placement's clouds are unprojected without librealsense's quarter-pixel decimation shift "
           "(UndoDecimationShift), which had biased the placement by 0.14 mm in height.",
           "",
           "Before these changes (dlppf at 731b728, seed 1, reports/calibration.md then): the turntable centre was "
           "0.170 mm off against a stated 1-sigma of 0.019 mm (8.9 sigma), the hand-eye 0.226 mm against 0.083, the "
           "top camera 0.139 mm against 0.035 and the placement 0.070 mm against 0.007 (10 sigma).",
           "",
           "Not modelled: the D435's decimation keeps the second nearest of four depths, so its depth reads about "
           "0.3 sigma_z near (`dlppf simulate noise`: 0.04 mm at 0.2 m, 0.27 mm at 0.5 m). That bias is common to "
           "every view and no residual shows it; it is what remains in the placement's wy and tz and in the "
           "eye-in-hand GT's optical-axis component (tz above)."]
    text = "\n".join(md) + "\n"
    out = pathlib.Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    print(text)


if __name__ == "__main__":
    main()
