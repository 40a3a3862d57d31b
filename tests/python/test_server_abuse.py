"""`dlppf serve` against hostile clients (loopback only, every loop bounded in count and time).

Each row of issue 27's table, sent by hand over raw sockets: the server stays up, a well-formed call from
another client is answered within 2 s, and the hostile request costs the server under 0.1 s of CPU.
"Another client" is another client address: the hostile connections come from 127.0.0.2 (all of
127.0.0.0/8 is loopback), the polite calls from 127.0.0.1, since the per-address connection cap is what
keeps one client from holding every slot. Then the token: a non-loopback bind needs one, a wrong or
missing token gets 401 (logged with the peer address, the token never), Basic and Bearer both work."""
import base64
import os
import pathlib
import signal
import socket
import struct
import subprocess
import threading
import time
import xmlrpc.client

import pytest

from conftest import DLPPF, start_server

HOSTILE = "127.0.0.2"
TOKEN = "s3cret-token-0123456789abcdef"


def _cpu_s(pid):
    """User + system CPU seconds of a process (from /proc: clock ticks)."""
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _connect(port, source=HOSTILE, timeout=10):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.settimeout(timeout)
    s.bind((source, 0))
    s.connect(("127.0.0.1", port))
    return s


def _http(body, content_length=None, extra=""):
    n = len(body) if content_length is None else content_length
    return (f"POST /RPC2 HTTP/1.1\r\nHost: localhost\r\nContent-Type: text/xml\r\nContent-Length: {n}\r\n{extra}\r\n"
            ).encode() + body


def _recv_all(s, limit=1 << 22):
    data = b""
    while len(data) < limit:
        try:
            chunk = s.recv(65536)
        except (ConnectionResetError, socket.timeout):
            break
        if not chunk:
            break
        data += chunk
    return data


def _call_xml(method, members=""):
    return (f'<?xml version="1.0"?><methodCall><methodName>{method}</methodName><params><param><value><struct>'
            f'{members}</struct></value></param></params></methodCall>').encode()


def _send_a_byte(socks):
    """One more byte of a trickled body on each socket (a cut or refused one is skipped)."""
    for s in socks:
        try:
            s.send(b"<", socket.MSG_DONTWAIT)
        except OSError:
            pass


def _polite_status(url):
    """A well-formed status call from 127.0.0.1; returns its wall time in seconds."""
    t = time.monotonic()
    proxy = xmlrpc.client.ServerProxy(url)
    assert "captures" in proxy.status()
    return time.monotonic() - t


@pytest.fixture(scope="module")
def server(dlppf, tmp_path_factory):
    out = tmp_path_factory.mktemp("abuse")
    url, proc = start_server(out, out / "port", "--objects", "3", "--header-timeout", "2")
    port = int((out / "port").read_text())
    yield url, port, proc
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)


def _assert_alive(url, proc):
    assert proc.poll() is None, f"the server died ({proc.returncode})"
    assert _polite_status(url) < 2.0


def test_deep_nesting_is_refused_cheaply(server):
    url, port, proc = server
    for depth in (400, 700, 20000):
        body = (b'<?xml version="1.0"?><methodCall><methodName>status</methodName><params><param>'
                + b"<value><array><data>" * depth + b"<value><int>1</int></value>" + b"</data></array></value>" * depth
                + b"</param></params></methodCall>")
        cpu = _cpu_s(proc.pid)
        s = _connect(port)
        s.sendall(_http(body))
        reply = _recv_all(s)
        s.close()
        assert b"200 OK" in reply and b"<fault>" in reply and b"nested deeper" in reply, reply[:400]
        assert _cpu_s(proc.pid) - cpu < 0.1
        _assert_alive(url, proc)


@pytest.mark.parametrize("levels", [8, 9, 12])
def test_entity_expansion_is_refused_before_parsing(server, levels):
    url, port, proc = server
    ents = '<!ENTITY a0 "lollollollollollollollollollol">' + "".join(
        f'<!ENTITY a{i} "{("&a" + str(i - 1) + ";") * 10}">' for i in range(1, levels + 1))
    body = (f'<?xml version="1.0"?><!DOCTYPE methodCall [{ents}]><methodCall><methodName>status</methodName>'
            f'<params><param><value><string>&a{levels};</string></value></param></params></methodCall>').encode()
    cpu = _cpu_s(proc.pid)
    s = _connect(port)
    s.sendall(_http(body))
    reply = _recv_all(s)
    s.close()
    assert b"<fault>" in reply and b"DOCTYPE declarations are refused" in reply, reply[:400]
    assert _cpu_s(proc.pid) - cpu < 0.1
    _assert_alive(url, proc)


def test_clients_that_hang_up_before_the_answer_do_not_kill_it(server):
    url, port, proc = server
    capture = _call_xml("capture", "<member><name>msg_id</name><value><int>1</int></value></member>"
                                   "<member><name>inline_image</name><value><boolean>1</boolean></value></member>")
    for i in range(30):
        s = _connect(port)
        s.sendall(_http(_call_xml("status") if i % 3 else capture))
        # Close with a reset (linger 0), so the server's write meets a dead socket: EPIPE, never SIGPIPE.
        s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        s.close()
    time.sleep(0.5)
    _assert_alive(url, proc)
    # A half-sent request, then a hang-up.
    for _ in range(10):
        s = _connect(port)
        s.sendall(_http(b"<?xml", content_length=4000))
        s.close()
    _assert_alive(url, proc)


@pytest.mark.slow
def test_stalled_connections_cannot_starve_the_rest(server):
    url, port, proc = server
    stalled, refused = [], 0
    for _ in range(49):
        s = _connect(port)
        try:
            s.sendall(_http(b"", content_length=500000))
            stalled.append(s)
        except OSError:
            refused += 1
    stop = threading.Event()

    def trickle():
        while not stop.is_set():
            _send_a_byte(stalled)
            stop.wait(1.0)

    t = threading.Thread(target=trickle)
    t.start()
    try:
        cpu = _cpu_s(proc.pid)
        worst = max(_polite_status(url) for _ in range(10))
        assert worst < 2.0, f"a status call took {worst:.2f} s"
        assert _cpu_s(proc.pid) - cpu < 0.5
        # Beyond the per-address cap (16) the hostile connections were answered 503 at once.
        busy = 0
        for s in stalled:
            s.settimeout(0.2)
            try:
                if s.recv(200).startswith(b"HTTP/1.1 503"):
                    busy += 1
            except (socket.timeout, ConnectionResetError):
                pass
        assert busy + refused >= 49 - 16
    finally:
        stop.set()
        t.join()
    # The 16 held ones are cut at their body deadline (2 s + 500000 B / 64 KiB/s = 9.6 s from the headers).
    deadline = time.monotonic() + 15
    open_ = list(stalled)
    while open_ and time.monotonic() < deadline:
        still = []
        for s in open_:
            s.settimeout(0.05)
            try:
                data = s.recv(4096)
                if data:
                    still.append(s)  # a 503 or the cut's 408: read on until the close
            except socket.timeout:
                still.append(s)
            except ConnectionResetError:
                pass
        open_ = still
        _send_a_byte(stalled)
        time.sleep(0.3)
    for s in stalled:
        s.close()
    assert not open_, f"{len(open_)} trickling connections were never cut"
    _assert_alive(url, proc)


def test_oversized_content_length_is_refused_before_the_body(server):
    url, port, proc = server
    t = time.monotonic()
    s = _connect(port)
    s.sendall(_http(b"", content_length=500_000_000))
    reply = _recv_all(s)
    s.close()
    assert reply.startswith(b"HTTP/1.1 413"), reply[:200]
    assert time.monotonic() - t < 1.0
    s = _connect(port)
    s.sendall(_http(b"", content_length=10 ** 20))  # beyond any integer type: still 413, not a parse error
    assert _recv_all(s).startswith(b"HTTP/1.1 413")
    s.close()
    for header in ("Transfer-Encoding: chunked\r\n",):
        s = _connect(port)
        s.sendall(b"POST /RPC2 HTTP/1.1\r\nHost: x\r\nContent-Type: text/xml\r\n" + header.encode() + b"\r\n5\r\nhello\r\n0\r\n\r\n")
        assert _recv_all(s).startswith(b"HTTP/1.1 411")
        s.close()
    _assert_alive(url, proc)


def test_headers_that_never_end_are_cut(server):
    url, port, proc = server
    s = _connect(port)
    s.sendall(b"POST /RPC2 HTTP/1.1\r\nHost: x\r\n")
    t = time.monotonic()
    data = _recv_all(s)  # the header deadline (2 s here) closes it
    s.close()
    assert time.monotonic() - t < 5.0, data[:200]
    _assert_alive(url, proc)


def test_half_a_header_then_a_hang_up_costs_no_cpu(server):
    url, port, proc = server
    cpu = _cpu_s(proc.pid)
    for _ in range(20):
        s = _connect(port)
        s.sendall(b"POST /RPC2 HTTP/1.1\r\nHost: x\r\nContent-")
        s.close()
    time.sleep(2.5)  # past the 2 s header deadline: a thread that spun on the hang-up would have burnt it
    assert _cpu_s(proc.pid) - cpu < 0.2
    _assert_alive(url, proc)


def test_oversized_headers_get_431(server):
    url, port, proc = server
    s = _connect(port)
    s.sendall(b"POST /RPC2 HTTP/1.1\r\nHost: x\r\n" + b"X-Pad: " + b"a" * 20000 + b"\r\n\r\n")
    assert _recv_all(s).startswith(b"HTTP/1.1 431")
    s.close()
    _assert_alive(url, proc)


@pytest.mark.parametrize("extra, status", [
    (b"", b"200"),
    (b"X-Pad: " + b"a" * 3700 + b"\r\n", b"200"),
    (b"X-Pad:nospace\r\n", b"400"),        # Abyss reads a name up to white space: refused before it
    (b"Bad Header\r\n", b"400"),
    (b" folded\r\n", b"400"),
    (b"Range: bytes=0-1\r\n", b"400"),
    (b"Host: x:0\r\n", b"400"),
    (b"Host: x:99999\r\n", b"400"),
    (b"X-Ctl: a\x01b\r\n", b"400"),
])
def test_header_lines_abyss_would_mishandle_get_400(server, extra, status):
    url, port, proc = server
    body = _call_xml("status")
    s = _connect(port)
    s.sendall(b"POST /RPC2 HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: text/xml\r\n" + extra
              + b"Content-Length: %d\r\n\r\n" % len(body) + body)
    reply = _recv_all(s)
    s.close()
    assert reply.startswith(b"HTTP/1.1 " + status), reply[:200]
    for line in (b"GET  /RPC2 HTTP/1.1", b"POST http://x/RPC2 HTTP/1.1", b"POST /R%zz HTTP/1.1", b"POST /RPC2 HTTP/2.0"):
        s = _connect(port)
        s.sendall(line + b"\r\nHost: x\r\n\r\n")
        assert _recv_all(s).startswith(b"HTTP/1.1 400"), line
        s.close()
    _assert_alive(url, proc)


def test_a_non_loopback_bind_needs_a_token(dlppf, tmp_path):
    p = dlppf("serve", "--out", tmp_path / "o", "--bind", "0.0.0.0", "--port", "0", check=False)
    assert p.returncode == 2 and "needs a token" in p.stderr and p.stderr.count("\n") == 1, p.stderr
    short = tmp_path / "short"
    short.write_text("abc\n")
    p = dlppf("serve", "--out", tmp_path / "o", "--token-file", short, "--port", "0", check=False)
    assert p.returncode == 2 and "16 to 256" in p.stderr and "abc" not in p.stderr, p.stderr


def test_token_wrong_missing_basic_and_bearer(tmp_path):
    token = tmp_path / "token"
    token.write_text(TOKEN + "\n")
    token.chmod(0o600)
    out = tmp_path / "serve"
    url, proc = start_server(out, tmp_path / "port", "--objects", "3", "--token-file", token)
    port = int((tmp_path / "port").read_text())
    try:
        with pytest.raises(xmlrpc.client.ProtocolError) as e:
            xmlrpc.client.ServerProxy(url).status()
        assert e.value.errcode == 401
        wrong = url.replace("http://", "http://lab:wrong-token-0123456789@")
        with pytest.raises(xmlrpc.client.ProtocolError) as e:
            xmlrpc.client.ServerProxy(wrong).status()
        assert e.value.errcode == 401
        # move_robot is refused like everything else, before its body is read.
        s = _connect(port, source="127.0.0.1")
        s.sendall(_http(_call_xml("move_robot"), extra="Authorization: Bearer nope\r\n"))
        assert _recv_all(s).startswith(b"HTTP/1.1 401")
        s.close()
        basic = url.replace("http://", f"http://lab:{TOKEN}@")
        assert "captures" in xmlrpc.client.ServerProxy(basic).status()
        s = _connect(port, source="127.0.0.1")
        s.sendall(_http(_call_xml("status"), extra=f"Authorization: Bearer {TOKEN}\r\n"))
        reply = _recv_all(s)
        s.close()
        assert b"200 OK" in reply and b"captures" in reply
        auth = base64.b64encode(f"x:{TOKEN}".encode()).decode()
        s = _connect(port, source="127.0.0.1")
        s.sendall(_http(_call_xml("status"), extra=f"Authorization: Basic {auth}\r\n"))
        assert b"captures" in _recv_all(s)
        s.close()
    finally:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0
    assert err.count("401 to 127.0.0.1:") == 3, err
    assert "no Authorization header" in err and "wrong token" in err
    assert TOKEN not in err and "wrong-token" not in err and "nope" not in err


def test_no_remote_shutdown(tmp_path):
    url, proc = start_server(tmp_path / "serve", tmp_path / "port", "--objects", "3", "--no-remote-shutdown")
    try:
        with pytest.raises(xmlrpc.client.Fault) as e:
            xmlrpc.client.ServerProxy(url).shutdown()
        assert "remote shutdown is disabled" in e.value.faultString
        _assert_alive(url, proc)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)
    assert proc.returncode == 0
