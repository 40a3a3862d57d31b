"""The rig protocol ("dlppf-rig-1") on the rig's side, in Python's standard library: an XML-RPC server
that serves a lab's robot, turntable and cameras to dlppf (`dlppf rig probe`, `dlppf collect --rig
remote`), as `dlppf rig serve --sim` serves the simulated rig. The wire format is the one of
src/server/rig_service.h:

  rig.info {}                        -> {format, name, cameras, placement: "operator" | "client" | "sim"}
  robot.move_to {T_base_flange: 16}  -> {T_base_flange}   (blocks; the pose the controller reports, mm)
  robot.pose {}                      -> {T_base_flange}
  turntable.rotate_to {angle_rad}    -> {angle_rad}       (blocks; the encoder reading)
  turntable.angle {}                 -> {angle_rad}
  camera.capture {camera}            -> a frame: {camera, timestamp_s, width, height, K (9, row-major),
                                        rgb (bytes, R G B), depth_width, depth_height, depth_K,
                                        depth_scale (mm per unit), depth (bytes, uint16 little-endian),
                                        optional disparity_* and baseline_mm (float32 little-endian px)}
  scene.place {obj_id}               -> {placed: true}    (the operator confirms the object is placed)
  shutdown {}                        -> true

A backend is any object with the methods of `Backend` below; `RigAdapter` checks every call before the
backend sees it (a malformed pose never reaches the robot) and every frame before it goes on the wire.
template.py is the lab's half (pyrealsense2, RTDE); DemoBackend is a synthetic rig used by the tests.
"""
import base64
import hmac
import math
import os
import socketserver
import struct
import sys
import threading
import time
import xmlrpc.client
import xmlrpc.server

FORMAT = "dlppf-rig-1"
MAX_REQUEST_BYTES = 1 << 20  # requests are a pose at most


class Backend:
    """What a rig adapter implements (units: mm, rad; T_base_flange row-major 4x4 as 16 floats)."""

    name = "rig"
    placement = "operator"  # "operator": place() asks the operator at the rig; "client": nobody here

    def cameras(self):
        """The camera names, e.g. ["hand", "top"]."""
        raise NotImplementedError

    def move_to(self, T_base_flange):
        """Moves the flange; returns when the motion has ended."""
        raise NotImplementedError

    def pose(self):
        """The flange pose the controller reports (16 floats)."""
        raise NotImplementedError

    def rotate_to(self, angle_rad):
        """Turns the disc; returns when the turn has ended."""
        raise NotImplementedError

    def angle(self):
        """The encoder reading, rad."""
        raise NotImplementedError

    def capture(self, camera):
        """One frame as a Frame."""
        raise NotImplementedError

    def place(self, obj_id):
        """Returns once object obj_id stands on the disc (the operator confirms)."""
        raise NotImplementedError


class Frame:
    """One RGB-D frame. rgb: width*height*3 bytes (R, G, B, row-major); depth: depth_width*depth_height
    uint16 values in units of depth_scale mm (0: none), as bytes (little-endian) or a sequence of ints;
    K, depth_K: (fx, fy, cx, cy)."""

    def __init__(self, width, height, K, rgb, depth_width, depth_height, depth_K, depth_scale, depth,
                 timestamp_s=None):
        self.width, self.height, self.K, self.rgb = width, height, K, rgb
        self.depth_width, self.depth_height, self.depth_K = depth_width, depth_height, depth_K
        self.depth_scale, self.depth = depth_scale, depth
        self.timestamp_s = time.time() if timestamp_s is None else timestamp_s


def _k9(K):
    fx, fy, cx, cy = (float(v) for v in K)
    return [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]


def encode_frame(camera, f):
    """The wire struct of a Frame; raises ValueError naming the field that is wrong."""
    for k in ("width", "height", "depth_width", "depth_height"):
        v = getattr(f, k)
        if not isinstance(v, int) or not 1 <= v <= 16384:
            raise ValueError(f"frame {camera}: {k} must be an int in [1, 16384], got {v!r}")
    for k in ("K", "depth_K"):
        v = getattr(f, k)
        if len(v) != 4 or not all(math.isfinite(x) for x in v) or v[0] <= 0 or v[1] <= 0:
            raise ValueError(f"frame {camera}: {k} must be (fx, fy, cx, cy), finite, fx and fy > 0")
    rgb = bytes(f.rgb)
    if len(rgb) != f.width * f.height * 3:
        raise ValueError(f"frame {camera}: rgb holds {len(rgb)} bytes, expected {f.width * f.height * 3}")
    n = f.depth_width * f.depth_height
    depth = f.depth if isinstance(f.depth, (bytes, bytearray)) else struct.pack(f"<{n}H", *f.depth)
    if len(depth) != 2 * n:
        raise ValueError(f"frame {camera}: depth holds {len(depth)} bytes, expected {2 * n}")
    if not (isinstance(f.depth_scale, (int, float)) and 0 < f.depth_scale <= 100):
        raise ValueError(f"frame {camera}: depth_scale must be in (0, 100] mm per unit")
    return {"camera": camera, "timestamp_s": float(f.timestamp_s), "width": f.width, "height": f.height,
            "K": _k9(f.K), "rgb": xmlrpc.client.Binary(rgb), "depth_width": f.depth_width,
            "depth_height": f.depth_height, "depth_K": _k9(f.depth_K), "depth_scale": float(f.depth_scale),
            "depth": xmlrpc.client.Binary(bytes(depth))}


def decode_depth(frame):
    """The depth of a wire frame (a dict from xmlrpc.client) as a list of mm floats, row-major."""
    raw = frame["depth"].data
    n = frame["depth_width"] * frame["depth_height"]
    return [v * frame["depth_scale"] for v in struct.unpack(f"<{n}H", raw)]


def _fault(message):
    return xmlrpc.client.Fault(1, message)


def _members(params, method):
    if len(params) == 0:
        return {}
    if len(params) != 1 or not isinstance(params[0], dict):
        raise _fault(f"{method}: expected one struct parameter")
    return params[0]


def _pose(m, method):
    T = m.get("T_base_flange")
    if not isinstance(T, list) or len(T) != 16:
        raise _fault(f"{method}: member 'T_base_flange' must be an array of 16 numbers")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in T):
        raise _fault(f"{method}: member 'T_base_flange' must hold finite numbers")
    R = [T[0:3], T[4:7], T[8:11]]
    for i in range(3):
        for j in range(3):
            dot = sum(R[i][k] * R[j][k] for k in range(3))
            if abs(dot - (1.0 if i == j else 0.0)) > 1e-4:
                raise _fault(f"{method}: member 'T_base_flange' is not a rigid transform")
    det = (R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1]) - R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0])
           + R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]))
    if det < 0 or T[12:16] != [0, 0, 0, 1]:
        raise _fault(f"{method}: member 'T_base_flange' is not a rigid transform")
    return [float(v) for v in T]


class RigAdapter:
    """The protocol's methods over a Backend: every call checked, one call at a time on the rig."""

    def __init__(self, backend, stop=None):
        self.backend = backend
        self.lock = threading.Lock()
        self.stop = stop
        self.calls = 0

    def dispatch(self, method, params):
        handlers = {"rig.info": self.info, "robot.move_to": self.move_to, "robot.pose": self.pose,
                    "turntable.rotate_to": self.rotate_to, "turntable.angle": self.angle,
                    "camera.capture": self.capture, "scene.place": self.place, "shutdown": self.shutdown}
        if method not in handlers:
            raise _fault(f"no method '{method}'; this rig has {', '.join(sorted(handlers))}")
        m = _members(params, method)
        try:
            with self.lock:
                r = handlers[method](m)
        except xmlrpc.client.Fault:
            raise
        except Exception as e:  # the backend's failure, reported to the client, the server stays up
            raise _fault(f"{method}: the rig failed: {type(e).__name__}: {e}")
        self.calls += 1
        return r

    def info(self, m):
        return {"format": FORMAT, "name": self.backend.name, "cameras": list(self.backend.cameras()),
                "placement": self.backend.placement}

    def move_to(self, m):
        self.backend.move_to(_pose(m, "robot.move_to"))
        return {"T_base_flange": _pose({"T_base_flange": list(self.backend.pose())}, "robot.pose (backend)")}

    def pose(self, m):
        return {"T_base_flange": _pose({"T_base_flange": list(self.backend.pose())}, "robot.pose (backend)")}

    def rotate_to(self, m):
        a = m.get("angle_rad")
        if not isinstance(a, (int, float)) or isinstance(a, bool) or not math.isfinite(a) or abs(a) > 4 * math.pi:
            raise _fault("turntable.rotate_to: member 'angle_rad' must be a finite number within [-4 pi, 4 pi]")
        self.backend.rotate_to(float(a))
        return {"angle_rad": float(self.backend.angle())}

    def angle(self, m):
        return {"angle_rad": float(self.backend.angle())}

    def capture(self, m):
        cam = m.get("camera")
        if cam not in self.backend.cameras():
            raise _fault(f"camera.capture: no camera {cam!r}; this rig has {', '.join(self.backend.cameras())}")
        return encode_frame(cam, self.backend.capture(cam))

    def place(self, m):
        obj = m.get("obj_id")
        if not isinstance(obj, int) or isinstance(obj, bool) or obj < 1:
            raise _fault("scene.place: member 'obj_id' must be a positive int")
        if self.backend.placement == "client":
            raise _fault(f"scene.place: this rig has no one to place objects; place object {obj} by hand")
        self.backend.place(obj)
        return {"placed": True}

    def shutdown(self, m):
        if self.stop:
            threading.Thread(target=self.stop, daemon=True).start()
        return True


class _Handler(xmlrpc.server.SimpleXMLRPCRequestHandler):
    rpc_paths = ("/RPC2", "/")
    token = ""
    timeout = 10  # s per socket read or write: a client that stalls is cut, the others are served

    def do_POST(self):
        if self.token:
            auth = self.headers.get("Authorization", "")
            given = ""
            if auth.startswith("Bearer "):
                given = auth[7:].strip()
            elif auth.startswith("Basic "):
                try:
                    given = base64.b64decode(auth[6:].strip()).decode("utf-8", "replace").partition(":")[2]
                except (ValueError, UnicodeError):
                    given = ""
            if not hmac.compare_digest(given.encode(), self.token.encode()):
                self.send_response(401)
                self.send_header("WWW-Authenticate", 'Basic realm="dlppf"')
                self.send_header("Content-Length", "0")
                self.end_headers()
                return
        length = self.headers.get("Content-Length", "")
        if not length.isdigit() or int(length) > MAX_REQUEST_BYTES:
            self.send_response(413 if length.isdigit() else 411)
            self.send_header("Content-Length", "0")
            self.end_headers()
            return
        super().do_POST()

    def log_message(self, fmt, *args):
        pass


def make_server(backend, host="127.0.0.1", port=8766, token=""):
    """A threaded XML-RPC server of `backend` (not yet serving: call serve_forever()); a host other than
    loopback needs a token."""
    if not host.startswith("127.") and not token:
        raise ValueError("a token is required to serve beyond loopback (--token-file)")
    handler = type("Handler", (_Handler,), {"token": token})
    server = _ThreadingServer((host, port), requestHandler=handler, allow_none=False, logRequests=False)
    adapter = RigAdapter(backend, stop=server.shutdown)
    server.register_instance(_Dispatcher(adapter))
    server.timeout = 5
    server.adapter = adapter
    return server


class _ThreadingServer(socketserver.ThreadingMixIn, xmlrpc.server.SimpleXMLRPCServer):
    """One thread per connection (the rig itself is used one call at a time: RigAdapter's lock)."""
    daemon_threads = True


class _Dispatcher:
    def __init__(self, adapter):
        self.adapter = adapter

    def _dispatch(self, method, params):
        return self.adapter.dispatch(method, params)


class DemoBackend(Backend):
    """A synthetic rig for the protocol's tests (no hardware): the hand camera sees a flat disc whose
    depth is the flange's height above it; colour is a ramp shifted by the turntable angle."""

    name = "demo rig (synthetic frames)"
    placement = "operator"

    def __init__(self, width=64, height=48):
        self.w, self.h = width, height
        self.T = [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 500.0, 0, 0, 0, 1.0]
        self.a = 0.0
        self.placed = []

    def cameras(self):
        return ["hand"]

    def move_to(self, T):
        self.T = list(T)

    def pose(self):
        return self.T

    def rotate_to(self, a):
        self.a = a

    def angle(self):
        return self.a

    def capture(self, camera):
        z = max(1.0, self.T[11])
        shift = int(round(math.degrees(self.a))) % 256
        rgb = bytes((x + shift) % 256 for y in range(self.h) for x in range(self.w) for _ in range(3))
        units = [int(round(z / 0.1))] * (self.w * self.h)
        f = 0.9 * self.w
        return Frame(self.w, self.h, (f, f, (self.w - 1) / 2, (self.h - 1) / 2), rgb, self.w, self.h,
                     (f, f, (self.w - 1) / 2, (self.h - 1) / 2), 0.1, units, timestamp_s=0.0)

    def place(self, obj_id):
        self.placed.append(obj_id)


def main_serve(backend, host, port, token, port_file=None, out=sys.stdout):
    server = make_server(backend, host, port, token)
    bound = server.server_address[1]
    if port_file:
        tmp = f"{port_file}.tmp"
        with open(tmp, "w") as f:
            f.write(f"{bound}\n")
        os.replace(tmp, port_file)
    print(f"dlppf rig adapter: listening on http://{host}:{bound}/RPC2 ({backend.name})", file=out, flush=True)
    try:
        server.serve_forever(poll_interval=0.2)
    finally:
        server.server_close()
    print(f"dlppf rig adapter: stopped after {server.adapter.calls} calls", file=out, flush=True)
