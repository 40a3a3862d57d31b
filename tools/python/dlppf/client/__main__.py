"""python3 -m dlppf.client run: the paper's client (Le et al., Section 3.3, Steps 1-7) against `dlppf serve`.

  report --run DIR --truth ground_truth.jsonl --out REPORT.md [--dlppf BIN]
      per-object scores (the run's results.csv scored by `dlppf eval`) and step timings.
  run --server URL --detector compact|maskrcnn --model MODEL --cycles N --out DIR
      [--classes 1,2,...] [--roi x,y,w,h] [--inline-image] [--threads T] [--timeout S] [--min-score S]

Per cycle: Msg 1 (capture) -> Msg 2 (image ready); the detector on the top view; OoIDH -> the pose query
list; per query Msg 3 (box centre + diameter) -> Msg 4 (A(X, Y, Zmin), the planned move); move_robot;
Msg 5 (arrived + class id) -> Msg 6 (the pose in the eye-in-hand camera); Step 7: the pose in the robot
base (T_base_cam x T_cam_obj). Writes DIR/messages.jsonl (every message with timestamps), DIR/results.csv
(BOP results layout, the poses in the robot base frame: scene_id 0, im_id = the capture),
DIR/timings.csv (per query: detection, mapping, move, capture, PPF, round trips, ms) and DIR/summary.json.
"""
import argparse
import sys

from ..detect.data import DataError
from .session import ClientError, report, run


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m dlppf.client")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--server", default="http://127.0.0.1:8765/RPC2")
    r.add_argument("--detector", default="compact", choices=["compact", "maskrcnn"])
    r.add_argument("--model", required=True)
    r.add_argument("--cycles", type=int, default=1)
    r.add_argument("--out", required=True)
    r.add_argument("--classes", default=None)
    r.add_argument("--roi", default=None)
    r.add_argument("--inline-image", action="store_true")
    r.add_argument("--threads", type=int, default=None)
    r.add_argument("--min-score", type=float, default=None,
                   help="score a detection needs to become a pose query (default: compact 0, maskrcnn 0.7)")
    r.add_argument("--timeout", type=float, default=120.0)
    r.add_argument("--quiet", action="store_true")
    rp = sub.add_parser("report")
    rp.add_argument("--run", required=True, help="the --out folder of a client run")
    rp.add_argument("--truth", required=True, help="the server's ground_truth.jsonl (or an older server's ground_truth.json)")
    rp.add_argument("--out", required=True)
    rp.add_argument("--models-info", default=None, help="BOP models_info.json (default: the server's DIR/models)")
    rp.add_argument("--made-by", default="", help="the commands that made the run, quoted in the report")
    rp.add_argument("--dlppf", default=None, help="the dlppf binary that scores the run (default: build/bin/dlppf, "
                                                  "else dlppf on PATH)")
    args = p.parse_args(argv)
    try:
        if args.command == "report":
            report(args)
            return 0
        if args.cycles < 1:
            raise ClientError("--cycles must be >= 1")
        run(args)
    except (ClientError, DataError) as e:
        print(f"dlppf.client: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
