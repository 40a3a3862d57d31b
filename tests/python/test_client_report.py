"""The client's report scores a run with `dlppf eval` (no metric of its own): a hand-made run against a
hand-made server truth, with one exact pose, one off by 6 degrees and one missing."""
import json
import pathlib
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
DLPPF = str(ROOT / "build" / "bin" / "dlppf")
sys.path.insert(0, str(ROOT / "tools" / "python"))


def _pose(angle_deg, t):
    a = np.radians(angle_deg)
    T = np.eye(4)
    T[:3, :3] = [[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]
    T[:3, 3] = t
    return T


def test_report_scores_the_run_with_dlppf_eval(tmp_path):
    serve = tmp_path / "serve"
    subprocess.run([DLPPF, "objects", "export", "--out", str(serve), "--ids", "1,3"], check=True, capture_output=True)
    (serve / "objects.json").write_text(json.dumps({"objects": [{"obj_id": 1, "name": "carton"}, {"obj_id": 3, "name": "duck"}]}))
    truth = {0: (3, _pose(10, [600, 0, 60])), 1: (3, _pose(40, [610, 5, 60])), 2: (1, _pose(0, [600, 0, 80]))}
    with open(serve / "ground_truth.jsonl", "w") as f:
        for cap, (obj, T) in truth.items():
            f.write(json.dumps({"capture": cap, "objects": [{"obj_id": obj, "target": True, "T_base_obj": T.reshape(-1).tolist()},
                                                           {"obj_id": 9, "target": False, "T_base_obj": np.eye(4).reshape(-1).tolist()}]}) + "\n")
    run = tmp_path / "client"
    run.mkdir()
    estimates = {0: truth[0][1], 1: truth[1][1] @ _pose(6, [0, 0, 0])}  # capture 2: no pose
    lines = ["scene_id,im_id,obj_id,score,R,t,time"]
    for cap, T in estimates.items():
        lines.append(f"0,{cap},3,1.0,{' '.join(f'{x:.9g}' for x in T[:3, :3].reshape(-1))},"
                     f"{' '.join(f'{x:.9g}' for x in T[:3, 3])},0.1")
    (run / "results.csv").write_text("\n".join(lines) + "\n")
    (run / "timings.csv").write_text("capture,query,obj_id,ppf_ms\n0,0,3,12.0\n1,0,3,14.0\n")
    (run / "messages.jsonl").write_text(json.dumps({"t": 1.7e9, "dir": "send", "method": "capture", "msg": {"msg_id": 1}}) + "\n")
    md = tmp_path / "report.md"
    p = subprocess.run(["/usr/bin/python3", "-m", "dlppf.client", "report", "--run", str(run), "--truth",
                        str(serve / "ground_truth.jsonl"), "--out", str(md), "--dlppf", DLPPF],
                       capture_output=True, text=True, env={"PYTHONPATH": str(ROOT / "tools" / "python")})
    assert p.returncode == 0, p.stderr
    rows = {l.split(" | ")[0][2:]: l.split(" | ") for l in md.read_text().splitlines() if l.startswith("| ") and "---" not in l}
    # duck: 2 cycles, 2 found, one within 5cm5deg (the other is 6 deg off) -> 50 %; median re of the two = 3 deg.
    assert rows["duck"][1:4] == ["2", "2", "50 %"], md.read_text()
    assert abs(float(rows["duck"][6]) - 3.0) < 0.05
    # carton: no estimate -> 0 found, 0 %.
    assert rows["carton"][1:4] == ["1", "0", "0 %"], md.read_text()
    # A binary that is not dlppf is one clear error, and no report is written.
    md2 = tmp_path / "report2.md"
    p = subprocess.run(["/usr/bin/python3", "-m", "dlppf.client", "report", "--run", str(run), "--truth",
                        str(serve / "ground_truth.jsonl"), "--out", str(md2), "--dlppf", "/bin/false"],
                       capture_output=True, text=True, env={"PYTHONPATH": str(ROOT / "tools" / "python")})
    assert p.returncode == 2 and "dlppf eval failed" in p.stderr and not md2.exists()
