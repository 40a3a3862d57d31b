"""The paper's client (Le et al., Section 3.3, Steps 1-7) against `dlppf serve`: one session of capture
cycles (run) and its report against the server's ground truth (report). `python3 -m dlppf.client` is its
command line."""
import csv
import io
import json
import pathlib
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import xmlrpc.client

import cv2
import numpy as np

from ..detect.ooidh import build_query_list


class ClientError(Exception):
    pass


class Logger:
    """Every message, one JSON object per line, with the wall time it was sent or received."""

    def __init__(self, path):
        self.f = open(path, "w")

    def log(self, direction, method, payload):
        clean = {k: v for k, v in payload.items() if k != "image_png"} if isinstance(payload, dict) else payload
        self.f.write(json.dumps({"t": round(time.time(), 6), "dir": direction, "method": method, "msg": clean}) + "\n")
        self.f.flush()

    def close(self):
        self.f.close()


def _call(proxy, log, method, params):
    log.log("send", method, params)
    t0 = time.time()
    try:
        reply = getattr(proxy, method)(params)
    except xmlrpc.client.Fault as f:
        log.log("fault", method, {"code": f.faultCode, "string": f.faultString})
        raise ClientError(f"{method}: server fault {f.faultCode}: {f.faultString}") from f
    except (OSError, xmlrpc.client.ProtocolError) as e:
        raise ClientError(f"{method}: cannot reach the server ({e})") from e
    rtt = 1000 * (time.time() - t0)
    log.log("recv", method, reply)
    return reply, rtt


def _mat(v):
    return np.array(v, dtype=float).reshape(4, 4)


# The score a detection needs to become a pose query, per detector, where --min-score is not given. The
# compact decoder applies its own peak threshold (0.3, src/detect/detector.h) and keeps every instance it
# gives. Mask R-CNN is loaded with torchvision's 0.05, as COCO scoring wants, and then gives low-scored boxes
# of other classes on one object; 0.7 is Matterport's DETECTION_MIN_CONFIDENCE, the implementation the
# paper fine-tuned (Section 4.1).
POSE_QUERY_MIN_SCORE = {"compact": 0.0, "maskrcnn": 0.7}


def pose_query_min_score(detector, min_score=None):
    """--min-score, or the detector's default when None; checked to be a score in [0, 1]."""
    threshold = POSE_QUERY_MIN_SCORE[detector] if min_score is None else min_score
    if not 0.0 <= threshold <= 1.0:
        raise ClientError(f"--min-score: expected a score in [0, 1], got {threshold}")
    return threshold


def confident(detections, min_score):
    """The detections that become pose queries: score >= min_score."""
    return [d for d in detections if d["score"] >= min_score]


def run(args):
    from ..detect.infer import load_runner
    min_score = pose_query_min_score(args.detector, args.min_score)  # fails before anything is written
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    detector = load_runner(args.detector, args.model, args.threads)
    try:
        roi = tuple(int(x) for x in args.roi.split(",")) if args.roi else None
        allowed = [int(c) for c in args.classes.split(",")] if args.classes else None
    except ValueError as e:
        raise ClientError(f"--roi/--classes: expected integers separated by commas ({e})") from e
    if roi is not None and (len(roi) != 4 or roi[2] <= 0 or roi[3] <= 0 or min(roi) < 0):
        raise ClientError("--roi: expected X,Y,W,H with W, H > 0")
    socket.setdefaulttimeout(args.timeout)
    proxy = xmlrpc.client.ServerProxy(args.server, allow_none=False)
    log = Logger(out / "messages.jsonl")
    results, timings = [], []
    session = None
    try:
        for cycle in range(args.cycles):
            t_cycle = time.time()
            req = {"msg_id": 1, "inline_image": bool(args.inline_image)}
            if session:
                req["session"] = session
            m2, rtt_capture = _call(proxy, log, "capture", req)
            session = m2["session"]
            if args.inline_image:
                image = cv2.imdecode(np.frombuffer(m2["image_png"].data, np.uint8), cv2.IMREAD_COLOR)
            else:
                image = cv2.imread(m2["image_path"], cv2.IMREAD_COLOR)
            if image is None:
                raise ClientError(f"capture {m2['capture']}: cannot read the top-view image {m2.get('image_path')}")
            dets, det_s = detector.detect(image, roi)
            counts, queries = build_query_list(confident(dets, min_score), allowed)
            log.log("local", "ooidh", {"capture": m2["capture"], "counts": {str(k): v for k, v in counts.items()},
                                       "queries": [{k: q[k] for k in ("query_id", "obj_id", "instance", "score", "u", "v", "diameter_px")}
                                                   for q in queries]})
            # The capture took the server's rig lease for this session (one cycle, one rig): every Msg 5 but
            # the last keeps it, and `release` ends it whatever happened to the last query.
            try:
                _run_queries(proxy, log, session, m2, queries, rtt_capture, det_s, t_cycle, results, timings)
            finally:
                _call(proxy, log, "release", {"session": session})
            if not args.quiet:
                sys.stderr.write(f"\rclient: cycle {cycle + 1}/{args.cycles}, {len(results)} poses")
                sys.stderr.flush()
        if not args.quiet:
            sys.stderr.write("\n")
    finally:
        log.close()
    _write_results(out / "results.csv", results)
    _write_timings(out / "timings.csv", timings)
    summary = {"cycles": args.cycles, "queries": len(timings), "poses": len(results), "server": args.server,
               "detector": args.detector, "session": session}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    print(json.dumps(summary))


def _run_queries(proxy, log, session, m2, queries, rtt_capture, det_s, t_cycle, results, timings):
    """Msg 3 -> 4, move_robot, Msg 5 -> 6 for each pose query of one capture (Steps 3-7)."""
    for i, q in enumerate(queries):
        t_query = time.time()
        row = {"capture": m2["capture"], "query": q["query_id"], "obj_id": q["obj_id"], "score_2d": round(q["score"], 4),
               "detect_ms": round(1000 * det_s, 3), "capture_top_rtt_ms": round(rtt_capture, 3)}
        try:
            # class_id: a server with --distance auto chooses the working distance from the class's size.
            m4, rtt3 = _call(proxy, log, "locate", {"msg_id": 3, "session": session, "u": float(q["u"]),
                                                     "v": float(q["v"]), "diameter_px": float(q["diameter_px"]),
                                                     "class_id": int(q["obj_id"])})
        except ClientError as e:
            row.update(status="locate failed", reason=str(e))
            timings.append(row)
            continue
        row.update(mapping_ms=round(m4["mapping_ms"], 3), locate_rtt_ms=round(rtt3, 3),
                   working_distance_mm=round(m4["working_distance_mm"], 1))
        if not m4["reachable"]:
            row.update(status="unreachable", reason=m4["reason"])
            timings.append(row)
            continue
        arrived, rtt_move = _call(proxy, log, "move_robot", {"session": session, "T_base_flange": m4["T_base_flange"]})
        row.update(move_ms=round(arrived["move_ms"], 3), move_rtt_ms=round(rtt_move, 3))
        m6, rtt5 = _call(proxy, log, "estimate", {"msg_id": 5, "session": session, "class_id": q["obj_id"],
                                                  "keep_lease": i + 1 < len(queries)})
        row.update(capture_ms=round(m6["timings"]["capture_ms"], 3), removal_ms=round(m6["timings"]["removal_ms"], 3),
                   ppf_ms=round(m6["timings"]["ppf_ms"], 3), estimate_rtt_ms=round(rtt5, 3))
        if not m6["found"]:
            row.update(status="not found", reason=m6["reason"])
            timings.append(row)
            continue
        # Step 7: the pose in the robot base, from the camera pose the server used.
        T_base_obj = _mat(m6["T_base_cam"]) @ _mat(m6["T_cam_obj"])
        row.update(status="ok", total_ms=round(1000 * (time.time() - t_query), 3))
        timings.append(row)
        results.append({"scene_id": 0, "im_id": m2["capture"], "obj_id": q["obj_id"], "score": m6["score"],
                        "R": T_base_obj[:3, :3].reshape(-1), "t": T_base_obj[:3, 3],
                        "time": time.time() - t_cycle})


def read_truth(path):
    """The server's ground truth: ground_truth.jsonl (one capture a line, appended as the server runs; a
    last line cut by a kill is skipped) or an older server's ground_truth.json (one array)."""
    path = pathlib.Path(path)
    text = path.read_text()
    if path.suffix != ".jsonl":
        return json.loads(text)
    return [json.loads(line) for line in text.splitlines(keepends=True) if line.endswith("\n") and line.strip()]


def _write_results(path, results):
    buf = io.StringIO()
    buf.write("scene_id,im_id,obj_id,score,R,t,time\n")
    for r in results:
        buf.write(f"{r['scene_id']},{r['im_id']},{r['obj_id']},{r['score']:.6f},"
                  f"{' '.join(f'{x:.9g}' for x in r['R'])},{' '.join(f'{x:.9g}' for x in r['t'])},{r['time']:.6f}\n")
    tmp = path.with_suffix(".csv.tmp")
    tmp.write_text(buf.getvalue())
    tmp.replace(path)


TIMING_FIELDS = ["capture", "query", "obj_id", "score_2d", "status", "detect_ms", "capture_top_rtt_ms", "mapping_ms",
                 "working_distance_mm", "locate_rtt_ms", "move_ms", "move_rtt_ms", "capture_ms", "removal_ms", "ppf_ms",
                 "estimate_rtt_ms", "total_ms", "reason"]


def _write_timings(path, rows):
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=TIMING_FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in TIMING_FIELDS})
    tmp.replace(path)


def object_names(models_info_path):
    """{obj_id: name} from the objects.json beside a BOP models folder (`dlppf objects export`, the server's
    DIR/objects.json, `dlppf objects import`); {} when there is none (the report then shows obj_NNNNNN)."""
    path = pathlib.Path(models_info_path).parent.parent / "objects.json"
    try:
        return {int(o["obj_id"]): str(o["name"]) for o in json.loads(path.read_text())["objects"]}
    except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError):
        return {}


def default_dlppf():
    """The dlppf binary: this checkout's build/bin/dlppf, else the one on PATH."""
    built = pathlib.Path(__file__).resolve().parents[4] / "build" / "bin" / "dlppf"
    return str(built) if built.exists() else (shutil.which("dlppf") or "dlppf")


def _truth_as_bop(truth, models_dir, root):
    """The server's truth as a BOP dataset under `root` that `dlppf eval` scores the client's results.csv
    against: split `base`, scene 0, image = the capture, the robot base as the 'camera' (the client writes its
    poses in the base frame), the turntable's target of each capture as the only target, the server's
    models."""
    (root / "models").symlink_to(pathlib.Path(models_dir).resolve(), target_is_directory=True)
    scene = root / "base" / "000000"
    scene.mkdir(parents=True)
    gt, cams, targets = {}, {}, []
    for t in truth:
        target = next((o for o in t["objects"] if o["target"]), None)
        if target is None:
            continue
        T = np.array(target["T_base_obj"], dtype=float).reshape(4, 4)
        im = int(t["capture"])
        gt[str(im)] = [{"obj_id": int(target["obj_id"]), "cam_R_m2c": T[:3, :3].reshape(-1).tolist(),
                        "cam_t_m2c": T[:3, 3].tolist()}]
        cams[str(im)] = {"cam_K": [1000.0, 0, 640, 0, 1000.0, 480, 0, 0, 1], "depth_scale": 1.0,
                         "cam_R_w2c": np.eye(3).reshape(-1).tolist(), "cam_t_w2c": [0.0, 0.0, 0.0]}
        targets.append({"scene_id": 0, "im_id": im, "obj_id": int(target["obj_id"]), "inst_count": 1})
    (scene / "scene_gt.json").write_text(json.dumps(gt))
    (scene / "scene_camera.json").write_text(json.dumps(cams))
    # The split's camera (the image size the scorer needs without depth images; no metric here uses it).
    (root / "camera_base.json").write_text(json.dumps({"cx": 640.0, "cy": 480.0, "fx": 1000.0, "fy": 1000.0,
                                                       "width": 1280, "height": 960, "depth_scale": 1.0}))
    (root / "targets.json").write_text(json.dumps(targets))


def score_with_dlppf_eval(dlppf, truth, results_csv, models_dir):
    """Each capture's target scored by `dlppf eval` (bop_toolkit's matching, the paper's 5cm5deg and BOP's
    MSSD, which counts a pose modulo the object's symmetries): {capture: (te_mm, re_deg)} for the
    captures with an estimate matched to their target, and the per-object recalls {metric: {obj_id: recall}}."""
    with tempfile.TemporaryDirectory(prefix="dlppf_client_eval_") as tmp:
        root = pathlib.Path(tmp)
        _truth_as_bop(truth, models_dir, root)
        out = root / "eval.json"
        p = subprocess.run([dlppf, "eval", "--dataset", str(root), "--split", "base", "--results", str(results_csv),
                            "--targets", str(root / "targets.json"), "--metrics", "5cm5deg,mssd", "--threads", "1",
                            "--out", str(out)], capture_output=True, text=True)
        if p.returncode != 0:
            raise ClientError(f"{results_csv}: dlppf eval failed: {p.stderr.strip()}")
        report = json.loads(out.read_text())
    per_capture = {int(smp["im_id"]): (float(smp["te_mm"]), float(smp["re_deg"]))
                   for smp in report["samples"] if smp.get("gt_index", -1) >= 0}
    recalls = {m: {int(k): float(v) for k, v in report["metrics"][m]["recall_per_object"].items()}
               for m in ("5cm5deg", "mssd")}
    return per_capture, recalls


def report(args):
    """A run of the client against the simulated server -> Markdown: per object the pose error against the
    server's ground truth and the median time of every step; then the message log of one cycle."""
    run_dir = pathlib.Path(args.run)
    try:
        truth = read_truth(args.truth)
        with open(run_dir / "results.csv") as f:
            results = list(csv.DictReader(f))
        with open(run_dir / "timings.csv") as f:
            timings = list(csv.DictReader(f))
        messages = [json.loads(l) for l in (run_dir / "messages.jsonl").read_text().splitlines()]
        info_path = pathlib.Path(args.models_info) if args.models_info else pathlib.Path(args.truth).parent / "models" / "models_info.json"
        names = object_names(info_path)
    except (OSError, json.JSONDecodeError) as e:
        raise ClientError(f"{run_dir}: not a client run with its ground truth ({e})") from e
    # The scores are dlppf eval's on the client's BOP results file: the client keeps no metric of its own.
    scored, recalls = score_with_dlppf_eval(args.dlppf or default_dlppf(), truth, run_dir / "results.csv", info_path.parent)
    rows = []
    for t in truth:
        target = next((o for o in t["objects"] if o["target"]), None)
        if target is None:
            continue
        mine = [r for r in results if int(r["im_id"]) == t["capture"] and int(r["obj_id"]) == target["obj_id"]]
        tm = [r for r in timings if int(r["capture"]) == t["capture"] and int(r["obj_id"]) == target["obj_id"]]
        row = {"capture": t["capture"], "obj": target["obj_id"], "found": bool(mine)}
        if t["capture"] in scored:
            te, re = scored[t["capture"]]
            row.update(te=te, re=re)
        if tm:
            row.update({k: float(tm[0][k]) for k in ("detect_ms", "mapping_ms", "move_ms", "capture_ms", "removal_ms",
                                                       "ppf_ms", "locate_rtt_ms", "estimate_rtt_ms", "total_ms") if tm[0].get(k)})
        rows.append(row)
    cols = [("detect_ms", "detection"), ("mapping_ms", "mapping (eq. 2)"), ("locate_rtt_ms", "Msg 3-4 round trip"),
            ("move_ms", "move"), ("capture_ms", "capture"), ("removal_ms", "cloud removal"), ("ppf_ms", "PPF"),
            ("estimate_rtt_ms", "Msg 5-6 round trip"), ("total_ms", "query total")]
    lines = [f"# The pipeline over the client-server interface ({len(rows)} cycles)", "",
             f"Commands: {args.made_by}" if args.made_by else "", "",
             "Per object (the turntable's target of each capture): the client's results.csv scored by `dlppf eval` "
             "against the simulator's truth (the paper's 5cm5deg; BOP's MSSD recall, which counts a pose modulo the "
             "object's symmetries in models_info; te and re of the matched estimates) and the time of every step, ms "
             "(median over the object's cycles; the simulated robot moves instantly, a real arm takes seconds).", "",
             "| object | cycles | found | 5cm5deg | MSSD | te mm | re deg | " + " | ".join(c[1] for c in cols) + " |",
             "|---|" + "---:|" * (6 + len(cols))]
    for obj in sorted({r["obj"] for r in rows}):
        rs = [r for r in rows if r["obj"] == obj]
        ok = [r for r in rs if "te" in r]
        rate = lambda m: f"{100 * recalls[m].get(obj, 0.0):.0f} %"
        med = lambda k, rr: f"{np.median([r[k] for r in rr if k in r]):.1f}" if any(k in r for r in rr) else "-"
        lines.append(f"| {names.get(obj, f'obj_{obj:06d}')} | {len(rs)} | {sum(r['found'] for r in rs)} | {rate('5cm5deg')} | "
                     f"{rate('mssd')} | {med('te', ok)} | {med('re', ok)} | " + " | ".join(med(k, rs) for k, _ in cols) + " |")
    first = next((m for m in messages if m["method"] == "capture"), None)
    if first:
        cycle, seen = [], 0
        for m in messages:
            if m["method"] == "capture" and m["dir"] == "send":
                seen += 1
            if seen == 1:
                cycle.append(m)
        t0 = cycle[0]["t"]
        lines += ["", "## The message log of the first cycle", "", "```"]
        for m in cycle:
            lines.append(f"+{1000 * (m['t'] - t0):9.1f} ms  {m['dir']:5s} {m['method']:10s} {json.dumps(m['msg'])}")
        lines.append("```")
    text = "\n".join(lines) + "\n"
    tmp = pathlib.Path(args.out + ".tmp")
    tmp.write_text(text)
    tmp.replace(args.out)
    print(f"wrote {args.out}")
