"""The paper's client-server interface end to end: `dlppf serve` on the simulated rig (a free loopback port,
started and stopped here) and `python3 -m dlppf.client run` with the default compact detector (trained by
tools/detector.sh when missing) run Steps 1-7 for three cycles on three objects; every pose is within
5 cm / 5 deg of the ground truth. Then a malformed-message suite against the same live server."""
import csv
import json
import os
import pathlib
import signal
import subprocess
import sys
import xmlrpc.client

import numpy as np
import pytest

from conftest import start_server

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools" / "python"))


@pytest.fixture(scope="module")
def server(dlppf, tmp_path_factory):
    out = tmp_path_factory.mktemp("serve")
    url, proc = start_server(out, out / "port", "--objects", "1,3,7", "--seed", "4")
    yield url, out, proc
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_three_cycles_of_steps_1_to_7_find_every_target(server, detector_model, tmp_path):
    url, serve_dir, proc = server
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tools" / "python"))
    out = tmp_path / "client"
    p = subprocess.run(["/usr/bin/python3", "-m", "dlppf.client", "run", "--server", url, "--detector", "compact",
                        "--model", str(detector_model), "--cycles", "3", "--out", str(out), "--quiet", "--threads", "2"],
                       capture_output=True, text=True, env=env, timeout=900)
    assert p.returncode == 0, p.stderr
    truth = [json.loads(l) for l in (serve_dir / "ground_truth.jsonl").read_text().splitlines()]
    assert [t["capture"] for t in truth] == [0, 1, 2]
    targets = {t["capture"]: next(o for o in t["objects"] if o["target"]) for t in truth}
    assert [targets[k]["obj_id"] for k in range(3)] == [1, 3, 7]
    results = _rows(out / "results.csv")
    for k in range(3):
        gt = np.array(targets[k]["T_base_obj"]).reshape(4, 4)
        mine = [r for r in results if int(r["im_id"]) == k and int(r["obj_id"]) == targets[k]["obj_id"]]
        assert mine, f"capture {k}: no pose of object {targets[k]['obj_id']} ({results})"
        R = np.array([float(x) for x in mine[0]["R"].split()]).reshape(3, 3)
        t = np.array([float(x) for x in mine[0]["t"].split()])
        te = np.linalg.norm(t - gt[:3, 3])
        re = np.degrees(np.arccos(np.clip((np.trace(R.T @ gt[:3, :3]) - 1) / 2, -1, 1)))
        assert te < 50 and re < 5, f"capture {k}: {te:.1f} mm, {re:.1f} deg"
    # Every message logged with a timestamp, in the paper's order for each query.
    msgs = [json.loads(l) for l in (out / "messages.jsonl").read_text().splitlines()]
    sent = [m["method"] for m in msgs if m["dir"] == "send"]
    assert sent[0] == "capture" and sent.count("capture") == 3
    first = sent[:4]
    assert first == ["capture", "locate", "move_robot", "estimate"]
    replies = [m["msg"].get("msg_id") for m in msgs if m["dir"] == "recv" and isinstance(m["msg"], dict)]
    assert {2, 4, 6} <= set(replies)
    assert all(m["t"] > 1e9 for m in msgs)
    timing = _rows(out / "timings.csv")
    ok = [r for r in timing if r["status"] == "ok"]
    assert len(ok) >= 3 and all(float(r["ppf_ms"]) > 0 and float(r["detect_ms"]) > 0 for r in ok)
    # The report against the server's truth names the objects from the server's objects.json (no copy of
    # the catalogue's names in the client) and counts every target within 5 cm / 5 deg.
    md = tmp_path / "report.md"
    p = subprocess.run(["/usr/bin/python3", "-m", "dlppf.client", "report", "--run", str(out), "--truth",
                        str(serve_dir / "ground_truth.jsonl"), "--out", str(md)], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    names = {o["obj_id"]: o["name"] for o in json.loads((serve_dir / "objects.json").read_text())["objects"]}
    rows = [l for l in md.read_text().splitlines() if l.startswith("| ") and "100 %" in l]
    assert sorted(l.split(" | ")[0][2:] for l in rows) == sorted(names[k] for k in (1, 3, 7)), md.read_text()


def test_malformed_messages_get_faults_and_the_server_stays_up(server):
    url, _, proc = server
    s = xmlrpc.client.ServerProxy(url)
    methods = s.system.listMethods()
    assert {"capture", "locate", "move_robot", "estimate", "status", "shutdown"} <= set(methods)
    faults = 0
    for call in [lambda: s.locate({"msg_id": 3}),                                  # no session
                 lambda: s.estimate({"msg_id": 5, "session": "nope", "class_id": 1}),
                 lambda: s.capture({"msg_id": "1"}),                               # wrong type
                 lambda: s.capture({"msg_id": 3}),                                 # wrong message
                 lambda: s.no_such_method({}),
                 lambda: s.capture(1, 2, 3)]:
        with pytest.raises(xmlrpc.client.Fault):
            call()
        faults += 1
    m2 = s.capture({"msg_id": 1, "inline_image": True})
    sess = m2["session"]
    import cv2
    png = cv2.imdecode(np.frombuffer(m2["image_png"].data, np.uint8), cv2.IMREAD_COLOR)
    assert png.shape == (m2["height"], m2["width"], 3) == (960, 1280, 3)
    with pytest.raises(xmlrpc.client.Fault) as e:                                  # out of order
        s.estimate({"msg_id": 5, "session": sess, "class_id": 1})
    assert "expected Msg 3" in e.value.faultString
    with pytest.raises(xmlrpc.client.Fault):
        s.locate({"msg_id": 3, "session": sess, "u": 1e9, "v": 10.0, "diameter_px": 40.0})
    # A huge payload (over the 1 MiB cap) is refused without taking the server down.
    with pytest.raises((xmlrpc.client.Fault, xmlrpc.client.ProtocolError, ConnectionError, OSError)):
        s.status({"padding": "x" * (2 << 20)})
    assert s.status({})["rig"] == "sim"
    assert proc.poll() is None
    # SIGTERM stops it cleanly.
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 0
    assert "stopped" in proc.stdout.read()


def test_serve_rejects_bad_options(dlppf, tmp_path):
    for args, word in [(["--port", "-1"], "--port"), (["--port", "70000"], "--port"), (["--bind", "300.1.1.1"], "bind"),
                       (["--objects", "0,3"], "objects"), (["--distance", "nan"], "distance"), (["--distance", "near"], "distance"),
                       (["--rig", "robot"], "--rig"),
                       (["--calibration", str(tmp_path / "none")], "--calibration")]:
        p = dlppf("serve", "--out", tmp_path / "o", *args, check=False)
        assert p.returncode == 2, (args, p.stderr)
        assert word in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    p = dlppf("serve", "--port", "0", check=False)
    assert p.returncode == 2 and "--out" in p.stderr


def test_client_bad_options_and_unreachable_server(tmp_path, detector_model):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tools" / "python"))
    run = lambda *a: subprocess.run(["/usr/bin/python3", "-m", "dlppf.client", "run", "--out", str(tmp_path / "c"), *map(str, a)],
                                    capture_output=True, text=True, env=env, timeout=120)
    p = run("--model", detector_model, "--roi", "1,2,x,4")
    assert p.returncode == 2 and "--roi" in p.stderr
    p = run("--model", detector_model, "--min-score", "1.5", "--out", tmp_path / "m")
    assert p.returncode == 2 and "--min-score" in p.stderr and not (tmp_path / "m").exists()
    p = run("--model", tmp_path / "nomodel")
    assert p.returncode == 2 and "not a compact model" in p.stderr
    # Nothing listens on port 9 of loopback (discard): a clear error, no traceback.
    p = run("--model", detector_model, "--server", "http://127.0.0.1:9/RPC2", "--timeout", "5")
    assert p.returncode == 2 and "cannot reach the server" in p.stderr and "Traceback" not in p.stderr


def test_pose_queries_keep_the_confident_detections_per_detector():
    from dlppf.client.session import ClientError, confident, pose_query_min_score
    dets = [{"score": s} for s in (0.95, 0.7, 0.69, 0.3, 0.06)]
    # Mask R-CNN's default, Matterport's 0.7, drops its low-scored alternatives; compact keeps what it gives.
    assert [d["score"] for d in confident(dets, pose_query_min_score("maskrcnn"))] == [0.95, 0.7]
    assert confident(dets, pose_query_min_score("compact")) == dets
    assert [d["score"] for d in confident(dets, pose_query_min_score("maskrcnn", 0.05))] == [0.95, 0.7, 0.69, 0.3, 0.06]
    assert [d["score"] for d in confident(dets, pose_query_min_score("compact", 0.5))] == [0.95, 0.7, 0.69]
    with pytest.raises(ClientError, match="--min-score"):
        pose_query_min_score("compact", -0.1)
