"""`dlppf serve` under load (loopback only, bounded in count and time): 16 concurrent clients x 1000 mixed
requests, a fifth of them malformed (unknown methods, wrong types, messages out of order, raw garbage),
and each client's session kept apart from the others'. No well-formed request may fault, the server
must stay up and stop cleanly on SIGTERM; p50/p99 latencies are printed."""
import http.client
import random
import signal
import subprocess
import threading
import time
import xmlrpc.client

from conftest import DLPPF

CLIENTS, REQUESTS = 16, 1000


def test_sixteen_clients_thousand_mixed_requests(tmp_path):
    port_file = tmp_path / "port"
    proc = subprocess.Popen([str(DLPPF), "serve", "--port", "0", "--port-file", str(port_file), "--out", str(tmp_path),
                             "--objects", "3", "--seed", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for _ in range(600):
            if port_file.exists() or proc.poll() is not None:
                break
            time.sleep(0.1)
        assert port_file.exists(), proc.stderr.read()
        port = int(port_file.read_text())
        url = f"http://127.0.0.1:{port}/RPC2"
        latencies, problems = [], []
        lock = threading.Lock()

        def client(c):
            rng = random.Random(100 + c)
            s = xmlrpc.client.ServerProxy(url)
            # Each client's own session: Msg 1 opens it; the next expected message is Msg 3.
            session = s.capture({"msg_id": 1})["session"]
            mine = []
            for r in range(REQUESTS):
                kind = rng.random()
                t0 = time.perf_counter()
                try:
                    if kind < 0.8:  # well-formed
                        st = s.status({})
                        if st.get("rig") != "sim":
                            raise AssertionError(f"bad status {st}")
                    elif kind < 0.85:
                        s.estimate({"msg_id": 5, "session": session, "class_id": 3})  # out of order
                        raise AssertionError("out-of-order message accepted")
                    elif kind < 0.9:
                        s.locate({"msg_id": "3", "session": session})  # wrong type
                        raise AssertionError("wrong type accepted")
                    elif kind < 0.95:
                        getattr(s, f"no_such_method_{r}")({})
                        raise AssertionError("unknown method accepted")
                    else:  # raw garbage over HTTP
                        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
                        conn.request("POST", "/RPC2", body=bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 600))),
                                     headers={"Content-Type": "text/xml"})
                        resp = conn.getresponse()
                        resp.read()
                        conn.close()
                except xmlrpc.client.Fault as f:
                    if kind < 0.8:
                        mine.append(f"well-formed request faulted: {f}")
                    elif 0.8 <= kind < 0.85 and "expected Msg 3" not in f.faultString:
                        mine.append(f"client {c}: its session lost its state: {f.faultString}")
                except AssertionError as e:
                    mine.append(str(e))
                except (OSError, http.client.HTTPException) as e:
                    mine.append(f"transport error: {e!r}")
                dt = time.perf_counter() - t0
                with lock:
                    latencies.append((kind < 0.8, dt))
            with lock:
                problems.extend(mine)

        threads = [threading.Thread(target=client, args=(c,)) for c in range(CLIENTS)]
        t0 = time.time()
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=600)
        wall = time.time() - t0
        assert not any(t.is_alive() for t in threads), "clients hung"
        assert not problems, problems[:5]
        assert proc.poll() is None, "the server died"
        ok = sorted(dt for good, dt in latencies if good)
        assert len(latencies) == CLIENTS * REQUESTS
        p50, p99 = ok[len(ok) // 2] * 1e3, ok[int(len(ok) * 0.99)] * 1e3
        print(f"{CLIENTS} clients x {REQUESTS} requests in {wall:.1f} s: well-formed p50 {p50:.2f} ms, p99 {p99:.2f} ms")
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
