"""`dlppf serve` under load (issue 11): 16 concurrent clients x 1000 mixed requests on loopback, bounded in
count and time. Each client opens its own session (Msg 1) and then mixes well-formed calls (status,
system.listMethods), calls its session's state machine must refuse (out of order, centre outside the image),
wrong types, unknown methods and raw garbage bodies. Checks: the server never crashes, no well-formed call
gets a fault, every refusal names the state of the caller's own session (sessions are isolated while 16 of
them change concurrently), and the server stops cleanly on SIGTERM with the clients' connections still
open. Prints p50/p99 latency and writes it to the test's tmp dir (server_load.json)."""
import http.client
import json
import random
import signal
import threading
import time
import urllib.parse
import xmlrpc.client

import pytest

from conftest import start_server

CLIENTS = 16
REQUESTS = 1000


@pytest.fixture()
def server(dlppf, tmp_path):
    # The clients keep their sessions mid-cycle and never send Msg 6: a short lease timeout lets each
    # capture take the rig from the previous (lapsed) holder instead of waiting 20 s per client.
    url, proc = start_server(tmp_path / "serve", tmp_path / "port", "--objects", "3", "--seed", "4",
                             "--lease-timeout", "0.1")
    yield url, proc
    if proc.poll() is None:
        proc.kill()
        proc.wait()


GARBAGE = [b"", b"<", b"not xml at all", b"<?xml version='1.0'?><methodCall><methodName>status",
           b"<methodCall><methodName>capture</methodName><params><param><value><struct><member><name>msg_id"
           b"</name><value><int>99999999999999999999</int></value></member></struct></value></param></params></methodCall>",
           b"<methodCall><methodName>locate</methodName><params><param><value><array><data>" + b"<value><i4>1</i4></value>" * 500
           + b"</data></array></value></param></params></methodCall>",
           bytes(range(256))]


class Client(threading.Thread):
    """One client: its own ServerProxy (keep-alive connection), session and expected session state."""

    def __init__(self, url, index):
        super().__init__(daemon=True)
        self.url, self.index = url, index
        self.rng = random.Random(1000 + index)
        self.latencies = []
        self.failures = []
        self.counts = {}

    def timed(self, kind, fn):
        t0 = time.perf_counter()
        try:
            return fn()
        finally:
            if kind != "capture":
                self.latencies.append(time.perf_counter() - t0)
            self.counts[kind] = self.counts.get(kind, 0) + 1

    def expect_fault(self, kind, fn, text=""):
        try:
            self.timed(kind, fn)
        except xmlrpc.client.Fault as f:
            if text not in f.faultString:
                self.failures.append(f"{kind}: fault '{f.faultString}' lacks '{text}'")
            return
        self.failures.append(f"{kind}: no fault")

    def garbage(self, host, port, path):
        body = self.rng.choice(GARBAGE)
        if self.rng.random() < 0.5:
            body = bytes(self.rng.getrandbits(8) for _ in range(self.rng.randint(1, 300)))

        def post():
            c = http.client.HTTPConnection(host, port, timeout=60)
            try:
                c.request("POST", path, body=body, headers={"Content-Type": "text/xml"})
                r = c.getresponse()
                return r.status, r.read()
            finally:
                c.close()
        status, reply = self.timed("garbage", post)
        # xmlrpc-c answers a malformed body with an HTTP 200 fault response (or an HTTP error status).
        if status == 200 and b"<fault>" not in reply:
            self.failures.append(f"garbage: HTTP 200 without a fault: {reply[:200]!r}")

    def run(self):
        try:
            self.work()
        except Exception as e:  # a crash, a dropped connection, a fault on a well-formed call
            self.failures.append(f"client {self.index}: {type(e).__name__}: {e}")

    def work(self):
        s = xmlrpc.client.ServerProxy(self.url)
        u = urllib.parse.urlparse(self.url)
        m2 = self.timed("capture", lambda: s.capture({"msg_id": 1}))
        session = m2["session"]
        state = "ready"
        if self.index % 2 == 0:  # half the clients move their session on to "located"
            m4 = self.timed("locate", lambda: s.locate({"msg_id": 3, "session": session, "u": m2["width"] / 2.0,
                                                        "v": m2["height"] / 2.0, "diameter_px": 180.0}))
            if m4["reachable"]:
                state = "located"
        while sum(self.counts.values()) < REQUESTS:
            r = self.rng.random()
            if r < 0.40:
                st = self.timed("status", lambda: s.status({}))
                if st["rig"] != "sim":
                    self.failures.append(f"status: {st}")
            elif r < 0.50:
                self.timed("listMethods", lambda: s.system.listMethods())
            elif r < 0.65:  # the session's state machine refuses a message out of order, naming its own state
                if state == "ready":
                    self.expect_fault("out_of_order", lambda: s.estimate({"msg_id": 5, "session": session, "class_id": 3}),
                                      "expected Msg 3 (locate) or Msg 1 (capture)")
                else:
                    self.expect_fault("out_of_order", lambda: s.capture({"msg_id": 1, "session": session}),
                                      "expected move_robot")
            elif r < 0.72:
                if state == "ready":
                    self.expect_fault("outside", lambda: s.locate({"msg_id": 3, "session": session, "u": 1e6, "v": 5.0,
                                                                   "diameter_px": 40.0}), "outside")
                else:
                    self.expect_fault("outside", lambda: s.locate({"msg_id": 3, "session": session, "u": 1e6, "v": 5.0,
                                                                   "diameter_px": 40.0}), "expected move_robot")
            elif r < 0.80:
                self.expect_fault("wrong_type", lambda: s.capture({"msg_id": "1"}), "must be an int")
            elif r < 0.85:
                self.expect_fault("unknown_method", lambda: s.fly({}))
            elif r < 0.90:
                self.expect_fault("unknown_session", lambda: s.locate({"msg_id": 3, "session": f"nope{self.index}",
                                                                       "u": 1.0, "v": 1.0, "diameter_px": 1.0}),
                                  "unknown session")
            else:
                self.garbage(u.hostname, u.port, u.path)


@pytest.mark.slow
def test_sixteen_clients_a_thousand_mixed_requests_each(server, tmp_path):
    url, proc = server
    clients = [Client(url, i) for i in range(CLIENTS)]
    t0 = time.perf_counter()
    for c in clients:
        c.start()
    for c in clients:
        c.join(timeout=600)
    wall = time.perf_counter() - t0
    assert not any(c.is_alive() for c in clients), "a client is still waiting after 600 s"
    failures = [f for c in clients for f in c.failures]
    assert not failures, failures[:10]
    assert proc.poll() is None, "the server died: " + proc.stderr.read()

    lat = sorted(x for c in clients for x in c.latencies)
    counts = {}
    for c in clients:
        for k, v in c.counts.items():
            counts[k] = counts.get(k, 0) + v
    p = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))] * 1000.0
    summary = {"clients": CLIENTS, "requests": sum(counts.values()), "wall_s": round(wall, 2), "by_kind": counts,
               "p50_ms": round(p(0.50), 2), "p99_ms": round(p(0.99), 2), "max_ms": round(lat[-1] * 1000.0, 2)}
    (tmp_path / "server_load.json").write_text(json.dumps(summary, indent=1))
    print("server load:", json.dumps(summary))
    assert summary["requests"] == CLIENTS * REQUESTS
    # No client waits on another's idle keep-alive connection (the old 4-slot server: p99 20 s).
    assert summary["p99_ms"] < 2000.0, summary

    s = xmlrpc.client.ServerProxy(url)
    st = s.status({})
    assert st["sessions"] == CLIENTS and st["captures"] == CLIENTS
    # SIGTERM with 17 keep-alive connections open: a clean stop.
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 0
    assert "stopped" in proc.stdout.read()
