"""python3 -m dlppf.rig serve --backend demo|template [--config FILE] [--host 127.0.0.1] [--port 8766]
                              [--port-file FILE] [--token-file FILE]

Serves a rig over the rig protocol (dlppf-rig-1) for dlppf's remote backend. --backend demo: the synthetic
rig of the tests; --backend template: dlppf/rig/template.py's LabBackend (D435, UR over RTDE, turntable,
operator), once the lab has filled in its LAB: lines, with --config its JSON (robot_ip, turntable_port)."""
import argparse
import sys

from dlppf.rig import DemoBackend, main_serve


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m dlppf.rig", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("serve", help="serve a rig over the rig protocol")
    s.add_argument("--backend", choices=["demo", "template"], required=True)
    s.add_argument("--config", help="the template backend's JSON")
    s.add_argument("--host", default="127.0.0.1")
    s.add_argument("--port", type=int, default=8766)
    s.add_argument("--port-file")
    s.add_argument("--token-file")
    a = p.parse_args(argv)
    token = ""
    if a.token_file:
        try:
            with open(a.token_file) as f:
                token = f.read().strip()
        except OSError as e:
            p.error(f"--token-file: {e}")
        if not token:
            p.error(f"--token-file: {a.token_file} holds no token")
    if a.backend == "demo":
        backend = DemoBackend()
    else:
        if not a.config:
            p.error("--backend template needs --config (robot_ip, turntable_port)")
        from dlppf.rig.template import LabBackend
        backend = LabBackend(a.config)
    try:
        main_serve(backend, a.host, a.port, token, a.port_file)
    except (OSError, ValueError) as e:
        print(f"python3 -m dlppf.rig: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
