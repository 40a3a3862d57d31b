"""The rig protocol across processes: `dlppf rig serve --sim` answered from Python's xmlrpc.client (frames
decoded by the adapter package's own decoder, hostile calls faulted, the server still up), and the
Python adapter (dlppf.rig, the half a lab's template plugs into) answered from dlppf's C++ client
(`dlppf rig probe`), with and without a token. The template's pose conversions are checked here; its
hardware calls cannot run (no robot or camera)."""
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time
import xmlrpc.client

import pytest

from conftest import DLPPF

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools" / "python"))

from dlppf.rig import decode_depth  # noqa: E402
from dlppf.rig.template import _matrix_from_tcp, _tcp_from_matrix  # noqa: E402

ENV = dict(os.environ, PYTHONPATH=str(ROOT / "tools" / "python"))


def _wait_for(port_file, proc):
    for _ in range(600):
        if port_file.exists() or proc.poll() is not None:
            break
        time.sleep(0.1)
    assert port_file.exists(), proc.communicate()[1] if proc.poll() is not None else "no port file"
    return f"http://127.0.0.1:{int(port_file.read_text())}/RPC2"


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)


@pytest.fixture(scope="module")
def sim_rig(tmp_path_factory):
    d = tmp_path_factory.mktemp("rig")
    proc = subprocess.Popen([str(DLPPF), "rig", "serve", "--sim", "--port", "0", "--port-file", str(d / "port"),
                             "--seed", "5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = _wait_for(d / "port", proc)
    yield url, proc
    _stop(proc)


def test_served_sim_rig_answers_the_protocol(sim_rig):
    url, proc = sim_rig
    rig = xmlrpc.client.ServerProxy(url)
    info = rig.rig.info({})
    assert info["format"] == "dlppf-rig-1" and info["placement"] == "sim"
    assert sorted(info["cameras"]) == ["hand", "top"]
    assert rig.scene.place({"obj_id": 2}) == {"placed": True}
    a = rig.turntable.rotate_to({"angle_rad": math.radians(60)})["angle_rad"]
    assert abs(a - math.radians(60)) < math.radians(1.0)  # the encoder: offset and noise, not the command
    assert rig.turntable.angle({})["angle_rad"] == a
    T = rig.robot.pose({})["T_base_flange"]
    assert len(T) == 16 and T[15] == 1.0
    # The hand camera 380 mm above the disc, looking down (the layout's hand-eye: camera at (0, 60, 40) mm
    # in the flange, axes aligned).
    T2 = [1.0, 0, 0, 600.0, 0, -1.0, 0, 60.0, 0, 0, -1.0, 440.0, 0, 0, 0, 1.0]
    moved = rig.robot.move_to({"T_base_flange": T2})["T_base_flange"]
    assert abs(moved[11] - T2[11]) < 1e-6
    hand = rig.camera.capture({"camera": "hand"})
    assert (hand["width"], hand["height"], hand["depth_width"], hand["depth_height"]) == (640, 480, 320, 240)
    assert len(hand["rgb"].data) == 640 * 480 * 3
    z = [v for v in decode_depth(hand) if v > 0]
    assert len(z) > 0.5 * 320 * 240
    assert 100 < sorted(z)[len(z) // 2] < 2000
    top = rig.camera.capture({"camera": "top"})
    assert top["width"] == 1280 and "disparity" in top and top["baseline_mm"] > 0
    assert len(top["disparity"].data) == top["disparity_width"] * top["disparity_height"] * 4


def test_hostile_calls_get_faults_and_the_rig_stays_up(sim_rig):
    url, proc = sim_rig
    rig = xmlrpc.client.ServerProxy(url)
    before = rig.robot.pose({})["T_base_flange"]
    sheared = list(before)
    sheared[1] += 0.3
    for call, why in [(lambda: rig.robot.move_to({"T_base_flange": sheared}), "not a rigid transform"),
                      (lambda: rig.robot.move_to({"T_base_flange": [1.0] * 15}), "16 numbers"),
                      (lambda: rig.robot.move_to("pose"), "must be a struct"),
                      (lambda: rig.turntable.rotate_to({"angle_rad": "north"}), "must be a number"),
                      (lambda: rig.camera.capture({"camera": "side"}), "this rig has hand, top"),
                      (lambda: rig.scene.place({"obj_id": 99}), "1..9"),
                      (lambda: rig.robot.pose({}, {}), "one struct")]:
        with pytest.raises(xmlrpc.client.Fault) as e:
            call()
        assert why in e.value.faultString
    assert rig.robot.pose({})["T_base_flange"] == before
    # A body above the cap is refused before it is read; a hang-up mid-request costs nothing.
    import http.client
    host, port = url.split("//")[1].split("/")[0].split(":")
    c = http.client.HTTPConnection(host, int(port), timeout=10)
    c.putrequest("POST", "/RPC2")
    c.putheader("Content-Length", str(64 << 20))
    c.endheaders()
    assert c.getresponse().status == 413
    c.close()
    import socket
    s = socket.create_connection((host, int(port)))
    s.sendall(b"POST /RPC2 HTTP/1.0\r\nContent-Length: 500\r\n\r\n<?xml")
    s.close()
    assert rig.rig.info({})["format"] == "dlppf-rig-1"
    assert proc.poll() is None


def test_rig_serve_refuses_bad_options(dlppf):
    for args, why in [(["--sim", "--hand-mode", "320x200"], "--hand-mode"), ([], "--sim"),
                      (["--sim", "--bind", "0.0.0.0"], "token"), (["--sim", "--depth-scale", "0"], "--depth-scale"),
                      (["--sim", "--occluders", "9"], "--occluders")]:
        p = dlppf("rig", "serve", *args, check=False)
        assert p.returncode == 2, (args, p.stderr)
        assert why in p.stderr, (args, p.stderr)


def _adapter(tmp_path, *extra):
    port_file = tmp_path / "adapter_port"
    proc = subprocess.Popen(["/usr/bin/python3",
                             "-m", "dlppf.rig", "serve", "--backend", "demo", "--port", "0",
                             "--port-file", str(port_file), *extra],
                            env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return _wait_for(port_file, proc), proc


def test_python_adapter_serves_dlppfs_client(dlppf, tmp_path):
    url, proc = _adapter(tmp_path)
    try:
        p = dlppf("rig", "probe", "--url", url, "--out", tmp_path / "rec")
        assert "demo rig (synthetic frames) (dlppf-rig-1), cameras hand, objects placed by operator" in p.stdout
        assert "camera hand: rgb 64x48 (fx 57.6), depth 64x48 (fx 57.6), 100.0 % valid, median 500.0 mm" in p.stdout
        cap = json.loads((tmp_path / "rec" / "captures.json").read_text())
        assert cap["format"] == "dlppf-recording-1"
        f = cap["frames"][0]
        assert f["camera"] == "hand" and f["width"] == 64 and f["T_base_flange"][11] == 500.0
        assert (tmp_path / "rec" / f["depth"]).exists()
        # The adapter checks calls before its backend sees them, as dlppf's server does.
        rig = xmlrpc.client.ServerProxy(url)
        with pytest.raises(xmlrpc.client.Fault, match="not a rigid transform"):
            rig.robot.move_to({"T_base_flange": [2.0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]})
        with pytest.raises(xmlrpc.client.Fault, match="no method"):
            rig.robot.jump({})
        assert rig.scene.place({"obj_id": 4}) == {"placed": True}
        assert rig.shutdown({}) is True
        proc.wait(timeout=30)
        assert "stopped after" in proc.stdout.read()
    finally:
        _stop(proc)


def test_python_adapter_with_a_token(dlppf, tmp_path):
    token = tmp_path / "token"
    token.write_text("a-token-of-the-lab-0123456789\n")
    token.chmod(0o600)
    url, proc = _adapter(tmp_path, "--token-file", str(token))
    try:
        p = dlppf("rig", "probe", "--url", url, check=False)
        assert p.returncode == 2 and "401" in p.stderr, p.stderr
        p = dlppf("rig", "probe", "--url", url, "--token-file", token)
        assert "cameras hand" in p.stdout
    finally:
        _stop(proc)


def test_template_pose_conversions_round_trip():
    for tcp in ([0.4, -0.2, 0.3, 0.0, 0.0, 0.0], [0.1, 0.2, 0.5, 0.3, -1.2, 0.7], [0.0, 0.0, 0.2, math.pi, 0.0, 0.0],
                [0.3, 0.1, 0.2, 0.0, 2.2, 2.2]):
        T = _matrix_from_tcp(tcp)
        back = _tcp_from_matrix(T)
        T2 = _matrix_from_tcp(back)
        assert max(abs(a - b) for a, b in zip(T, T2)) < 1e-9, (tcp, back)
        assert abs(T[3] - tcp[0] * 1000) < 1e-9 and T[15] == 1.0


def test_vision_server_drives_a_remote_rig(dlppf, calibrated, detector_model, tmp_path):
    """`dlppf serve --rig remote`: the paper's Steps 1-7 on a rig reached over the rig protocol (here the
    served simulator, the duck placed upright at the disc's centre), with the rig's calibration."""
    root, _ = calibrated
    rig_dir = tmp_path / "rig"
    rig_dir.mkdir()
    rig = subprocess.Popen([str(DLPPF), "rig", "serve", "--sim", "--seed", "4", "--port", "0",
                            "--port-file", str(rig_dir / "port")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        rig_url = _wait_for(rig_dir / "port", rig)
        assert xmlrpc.client.ServerProxy(rig_url).scene.place({"obj_id": 3}) == {"placed": True}
        from conftest import start_server
        url, server = start_server(tmp_path / "serve", tmp_path / "serve_port", "--rig", "remote", "--rig-url", rig_url,
                                   "--calibration", root / "res")
        try:
            out = tmp_path / "client"
            p = subprocess.run(["/usr/bin/python3", "-m", "dlppf.client", "run", "--server", url, "--detector", "compact",
                                "--model", str(detector_model), "--cycles", "1", "--out", str(out), "--quiet"],
                               capture_output=True, text=True, env=ENV, timeout=600)
            assert p.returncode == 0, p.stderr
            import csv
            rows = [r for r in csv.DictReader(open(out / "results.csv")) if int(r["obj_id"]) == 3]
            assert rows, (out / "results.csv").read_text()
            t = [float(x) for x in rows[0]["t"].split()]
            R = [float(x) for x in rows[0]["R"].split()]
            # Upright at the disc's centre (600, 0, 20) mm, the box's middle 45 mm above it.
            assert math.dist(t, [600.0, 0.0, 20.0 + 45.0]) < 50, t
            assert math.degrees(math.acos(max(-1.0, min(1.0, (R[0] + R[4] + R[8] - 1) / 2)))) < 5, R
        finally:
            _stop(server)
    finally:
        _stop(rig)
    p = dlppf("serve", "--out", tmp_path / "s2", "--rig", "remote", "--calibration", root / "res", check=False)
    assert p.returncode == 2 and "--rig-url" in p.stderr
