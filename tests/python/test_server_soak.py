"""A soak of `dlppf serve` on loopback: a thousand lease cycles (capture, locate, release, status) with
faults and hostile requests mixed in, bounded in time. Memory stays flat after warm-up and disk grows
linearly: ground_truth.jsonl by one line per capture, the top images capped by --keep-images."""
import os
import pathlib
import signal
import socket
import time
import xmlrpc.client

from conftest import start_server

import pytest

pytestmark = pytest.mark.slow  # the full tier only (conftest.py)

CYCLES = 1000
# Bounds the run, not its speed: 1000 cycles took 87 s on CI's 2 cores and ~300 s on a slower 2-core VM
# (each capture renders the top view, 1280x960 colour and 640x480 stereo depth).
TIME_LIMIT_S = 480
KEEP = 50


def _rss_kb(pid):
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError("no VmRSS")


def _raw(port, body):
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    s.sendall(f"POST /RPC2 HTTP/1.1\r\nHost: x\r\nContent-Type: text/xml\r\nContent-Length: {len(body)}\r\n\r\n".encode()
              + body)
    data = b""
    while chunk := s.recv(65536):
        data += chunk
    s.close()
    return data


def test_a_thousand_cycles_flat_memory_linear_disk(dlppf, tmp_path):
    out = tmp_path / "serve"
    url, proc = start_server(out, tmp_path / "port", "--objects", "1,3,7", "--keep-images", KEEP)
    port = int((tmp_path / "port").read_text())
    proxy = xmlrpc.client.ServerProxy(url)
    deep = (b'<?xml version="1.0"?><methodCall><methodName>status</methodName><params><param>'
            + b"<value><array><data>" * 300 + b"</data></array></value>" * 300 + b"</param></params></methodCall>")
    rss, journal = {}, {}
    session = None
    start = time.monotonic()
    try:
        done = 0
        while done < CYCLES and time.monotonic() - start < TIME_LIMIT_S:
            req = {"msg_id": 1}
            if session and done % 100:  # a new session every 100 cycles: sessions come and go
                req["session"] = session
            m2 = proxy.capture(req)
            session = m2["session"]
            try:
                proxy.locate({"msg_id": 3, "session": session, "u": 640.0, "v": 480.0, "diameter_px": 150.0})
            except xmlrpc.client.Fault:
                pass  # nothing under the centre in some scenes: a fault, and the cycle goes on
            assert proxy.release({"session": session})["released"]
            assert proxy.status()["captures"] == done + 1
            if done % 10 == 0:
                assert b"<fault>" in _raw(port, deep)
                assert b"<fault>" in _raw(port, b"<?xml version='1.0'?><methodCall><methodName>nope</methodName></methodCall>")
            done += 1
            if done % 25 == 0:
                rss[done] = _rss_kb(proc.pid)
            if done in (100, 400, 700, 1000):
                journal[done] = (out / "ground_truth.jsonl").stat().st_size
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    assert proc.returncode == 0
    assert done == CYCLES, f"only {done} cycles in {TIME_LIMIT_S} s"
    # Flat memory after the warm-up (PPF models, render caches, the worker pool's stacks). The server maps
    # its large images on their own (a fixed mmap threshold) and serves connections from a bounded pool
    # (so per-thread library state stays bounded); the RSS floor moved by under 1 MB in 1000 cycles here.
    # Before either, it climbed in ~5 MB steps (CI saw +18 MB). The lowest RSS of cycles 100-300 is compared
    # with that of cycles 800-1000: a leak of a frame per 100 cycles (60 MB here), of 10 KB per request
    # (28 MB) or of 2 KB per request (5.6 MB) raises it past the 4 MB bound.
    early = min(v for k, v in rss.items() if 100 <= k <= 300)
    late = min(v for k, v in rss.items() if k >= 800)
    assert late - early < 4 * 1024, f"RSS floor {early} -> {late} kB ({rss})"
    # Linear disk: the journal grows by about the same bytes per capture throughout.
    lines = (out / "ground_truth.jsonl").read_text().splitlines()
    assert len(lines) == CYCLES
    per_capture = [(journal[b] - journal[a]) / (b - a) for a, b in zip(sorted(journal), sorted(journal)[1:])]
    assert max(per_capture) < 1.2 * min(per_capture), per_capture
    # Bounded images: only the last KEEP top views are kept.
    tops = sorted(p.name for p in (out / "top").iterdir())
    assert len(tops) == KEEP and tops[0] == f"{CYCLES - KEEP:06d}.png" and tops[-1] == f"{CYCLES - 1:06d}.png"
    print(f"soak: {done} cycles in {time.monotonic() - start:.0f} s, RSS floor {early} -> {late} kB, "
          f"max {max(rss.values())} kB, journal bytes per capture "
          f"{[round(x) for x in per_capture]}")
