"""The lab's half of the rig protocol: a Backend for a real rig, to copy and fill in.

NOT RUN HERE: this repository has no robot, camera or turntable, so the calls into pyrealsense2, ur_rtde
and the turntable's controller below were written from their documentation and never executed. The
protocol half they plug into (dlppf.rig: RigAdapter, make_server, encode_frame) is the tested one:
tests/python/test_rig_protocol.py drives it with DemoBackend through dlppf's own client.

What a lab writes: the marked `LAB:` lines of this file (connection addresses, the turntable's
controller, the top camera's SDK). Run it beside the rig:

    python3 -m dlppf.rig serve --backend template --config my_rig.json --port 8766

and point dlppf at it: `dlppf rig probe --url http://127.0.0.1:8766/RPC2`, then `dlppf collect --rig
remote --url ...`. Serve on loopback and tunnel (ssh -L) when dlppf runs on another machine.

Frames: hand = Intel RealSense D435 on the flange. Depth is aligned to the colour stream (rs.align, so
both share the colour camera's optical centre, as the protocol requires) and decimated by 2 as the
paper's 320x240 (librealsense's decimation filter, magnitude 2). Units: mm and rad on the wire; the
D435's depth units (default 1 mm) become depth_scale.
"""
import json
import math

from dlppf.rig import Backend, Frame


def _matrix_from_tcp(p):
    """ur_rtde's TCP pose [x, y, z (m), rx, ry, rz (axis-angle, rad)] -> 16 floats, row-major, mm."""
    x, y, z, rx, ry, rz = p
    th = math.sqrt(rx * rx + ry * ry + rz * rz)
    if th < 1e-12:
        R = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    else:
        kx, ky, kz = rx / th, ry / th, rz / th
        c, s, v = math.cos(th), math.sin(th), 1 - math.cos(th)
        R = [[kx * kx * v + c, kx * ky * v - kz * s, kx * kz * v + ky * s],
             [kx * ky * v + kz * s, ky * ky * v + c, ky * kz * v - kx * s],
             [kx * kz * v - ky * s, ky * kz * v + kx * s, kz * kz * v + c]]
    return [R[0][0], R[0][1], R[0][2], x * 1000, R[1][0], R[1][1], R[1][2], y * 1000,
            R[2][0], R[2][1], R[2][2], z * 1000, 0.0, 0.0, 0.0, 1.0]


def _tcp_from_matrix(T):
    """16 floats, row-major, mm -> ur_rtde's [x, y, z (m), rx, ry, rz]."""
    R = [T[0:3], T[4:7], T[8:11]]
    c = max(-1.0, min(1.0, (R[0][0] + R[1][1] + R[2][2] - 1) / 2))
    th = math.acos(c)
    if th < 1e-9:
        r = [0.0, 0.0, 0.0]
    elif math.pi - th < 1e-6:  # 180 deg: the axis from the diagonal
        k = [math.sqrt(max(0.0, (R[i][i] + 1) / 2)) for i in range(3)]
        i = max(range(3), key=lambda j: k[j])
        for j in range(3):
            if j != i:
                k[j] = math.copysign(k[j], R[i][j])
        r = [th * v for v in k]
    else:
        s = 2 * math.sin(th)
        r = [th * (R[2][1] - R[1][2]) / s, th * (R[0][2] - R[2][0]) / s, th * (R[1][0] - R[0][1]) / s]
    return [T[3] / 1000, T[7] / 1000, T[11] / 1000, *r]


class LabBackend(Backend):
    """A UR-class arm over RTDE, a D435 on its flange, a turntable on a serial controller, an operator."""

    name = "lab rig"
    placement = "operator"

    def __init__(self, config_path):
        with open(config_path) as f:
            cfg = json.load(f)  # {"robot_ip": ..., "turntable_port": ..., "speed": 0.1, "accel": 0.3}
        import pyrealsense2 as rs  # LAB: Intel's SDK (pip install pyrealsense2)
        import rtde_control  # LAB: ur_rtde (pip install ur_rtde); a ROS lab calls MoveIt here instead
        import rtde_receive

        self.rs = rs
        self.speed, self.accel = cfg.get("speed", 0.1), cfg.get("accel", 0.3)
        self.ctrl = rtde_control.RTDEControlInterface(cfg["robot_ip"])  # LAB: the controller's address
        self.recv = rtde_receive.RTDEReceiveInterface(cfg["robot_ip"])
        self.ctrl.setTcp([0, 0, 0, 0, 0, 0])  # poses are the flange's: the hand-eye calibration adds the camera
        self.pipe = rs.pipeline()
        rc = rs.config()
        rc.enable_stream(rs.stream.depth, 640, 480, rs.format.z16, 30)
        rc.enable_stream(rs.stream.color, 640, 480, rs.format.rgb8, 30)
        profile = self.pipe.start(rc)
        self.depth_scale_mm = profile.get_device().first_depth_sensor().get_depth_scale() * 1000.0
        self.align = rs.align(rs.stream.color)
        self.decimate = rs.decimation_filter()
        self.decimate.set_option(rs.option.filter_magnitude, 2)
        self.turntable = self._open_turntable(cfg["turntable_port"])
        self.angle_rad = 0.0

    def _open_turntable(self, port):
        # LAB: the turntable's controller, e.g. a stepper driver on a serial port (pyserial):
        #   import serial; return serial.Serial(port, 115200, timeout=30)
        raise NotImplementedError("LAB: open the turntable controller here")

    def cameras(self):
        return ["hand"]  # LAB: add "top" with the top camera's SDK in capture()

    def move_to(self, T):
        if not self.ctrl.moveL(_tcp_from_matrix(T), self.speed, self.accel):  # blocks until the motion ends
            raise RuntimeError("moveL refused the pose (unreachable or protective stop)")

    def pose(self):
        return _matrix_from_tcp(self.recv.getActualTCPPose())  # what the controller reports

    def rotate_to(self, angle_rad):
        # LAB: command the turn and wait for the controller's "done", e.g.
        #   self.turntable.write(f"G0 A{math.degrees(angle_rad):.3f}\n".encode()); self.turntable.readline()
        raise NotImplementedError("LAB: turn the disc here")

    def angle(self):
        # LAB: read the encoder, e.g. self.turntable.write(b"M114\n"); parse the reply (degrees -> rad)
        raise NotImplementedError("LAB: read the turntable encoder here")

    def capture(self, camera):
        if camera != "hand":
            raise NotImplementedError("LAB: the top camera's SDK (e.g. an rc_visard over GigE Vision) here")
        frames = self.align.process(self.pipe.wait_for_frames())
        color, depth = frames.get_color_frame(), self.decimate.process(frames.get_depth_frame())
        ci = color.profile.as_video_stream_profile().intrinsics
        di = depth.profile.as_video_stream_profile().intrinsics
        return Frame(ci.width, ci.height, (ci.fx, ci.fy, ci.ppx, ci.ppy), bytes(color.get_data()),
                     di.width, di.height, (di.fx, di.fy, di.ppx, di.ppy), self.depth_scale_mm,
                     bytes(depth.get_data()), timestamp_s=color.get_timestamp() / 1000.0)

    def place(self, obj_id):
        input(f"place object {obj_id} upright at the disc's centre, then press Enter: ")
