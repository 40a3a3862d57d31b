"""python3 -m dlppf.plots sweep DIR: draws DIR/figure20.png and DIR/distance_curve.png from a finished
`dlppf sweep` (DIR/results/*.csv, DIR/distance_curve.csv, DIR/summary.json).

figure20.png is the paper's Figure 20: the per-axis translation (X, Y, Z, mm) and rotation (RX, RY, RZ,
deg) errors, in the object frame, of the samples of the proposed pipeline that pass 3cm3deg, per object.
distance_curve.png: 5cm5deg, 3cm3deg and ADD recall and the median PPF time against the working distance, with
the configurations of an active working distance ("distance_mm": "auto") at their mean distance.
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


class PlotError(Exception):
    pass


def read_csv(path):
    """Rows of a dlppf CSV (its first lines may be '# ' stamps) and the stamp."""
    if not os.path.isfile(path):
        raise PlotError(f"{path}: no such file (run `dlppf sweep` first)")
    stamp = ""
    lines = []
    with open(path, newline="") as f:
        for line in f:
            if line.startswith("#"):
                stamp = stamp or line[1:].strip()
            else:
                lines.append(line)
    rows = list(csv.DictReader(lines))
    return rows, stamp


def save(fig, path, stamp):
    fig.text(0.01, 0.005, stamp, fontsize=6, color="0.4", ha="left", va="bottom")
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110, metadata={"Software": "dlppf.plots", "Description": stamp})
    plt.close(fig)
    os.replace(tmp, path)


def figure20(directory, config="proposed_200"):
    rows, stamp = read_csv(os.path.join(directory, "results", config + ".csv"))
    with open(os.path.join(directory, "summary.json")) as f:
        summary = json.load(f)
    names = summary.get("object_names", {})
    objects = summary.get("objects", sorted({int(r["obj_id"]) for r in rows}))
    ok = [r for r in rows if r["pass_3cm3deg"] == "1"]
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    labels = [names.get(str(o), str(o)) for o in objects]
    for row, (kind, unit, cols) in enumerate([("translation", "mm", ["te_x_mm", "te_y_mm", "te_z_mm"]),
                                              ("rotation", "deg", ["re_x_deg", "re_y_deg", "re_z_deg"])]):
        for k, col in enumerate(cols):
            ax = axes[row][k]
            data = [[float(r[col]) for r in ok if int(r["obj_id"]) == o] for o in objects]
            ax.boxplot([d if d else [float("nan")] for d in data], showfliers=True, flierprops={"markersize": 2})
            ax.axhline(0.0, color="0.6", linewidth=0.6)
            ax.set_title(f"{kind} {['X', 'Y', 'Z'][k] if row == 0 else ['RX', 'RY', 'RZ'][k]} ({unit})", fontsize=10)
            ax.set_xticks(range(1, len(objects) + 1))
            ax.set_xticklabels(labels, rotation=45, fontsize=8)
            ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"Error distribution of the {len(ok)} samples of {config} within 3cm3deg "
                 f"(of {len(rows)}), object frame, vs the calibrated GT (cf. Le et al. Fig. 20)", fontsize=11)
    fig.tight_layout(rect=(0, 0.02, 1, 0.96))
    save(fig, os.path.join(directory, "figure20.png"), stamp)
    return len(ok)


def distance_curve(directory):
    rows, stamp = read_csv(os.path.join(directory, "distance_curve.csv"))
    if not rows:
        raise PlotError(f"{directory}/distance_curve.csv: no rows")
    d = [float(r["distance_mm"]) / 1000.0 for r in rows]
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for col, label, style in [("pass_5cm5deg_pct", "5cm5deg", "o-"), ("pass_3cm3deg_pct", "3cm3deg", "s-"),
                              ("pass_add_pct", "ADD(-S)", "^-")]:
        ax.plot(d, [float(r[col]) for r in rows], style, label=label)
    ax.set_xlabel("working distance of the one-stage move (m)")
    ax.set_ylabel("recall (%)")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    # The active working distance ("distance_mm": "auto"): one distance per class; drawn at their mean.
    auto = []
    summary = os.path.join(directory, "summary.json")
    if os.path.isfile(summary):
        with open(summary) as f:
            confs = json.load(f).get("configurations", {})
        auto = [(n, c) for n, c in sorted(confs.items()) if isinstance(c.get("distance_mm"), list) and c["distance_mm"]]
    for name, c in auto:
        x = c["distance_mm"][-1] / 1000.0
        ax.plot([x], [c["pass_5cm5deg_pct"][-1]], "*", markersize=13, color="tab:red",
                label=f"{name}: 5cm5deg at a per-class distance (mean {x:.2f} m)")
    ax2 = ax.twinx()
    ax2.plot(d, [float(r["ppf_ms_median"]) for r in rows], "k--", label="PPF ms (median)")
    for name, c in auto:
        ax2.plot([c["distance_mm"][-1] / 1000.0], [c["ppf_ms_median"]], "kx", markersize=9, label=f"{name}: PPF ms (median)")
    ax2.set_ylabel("PPF time, median (ms)")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="lower left", fontsize=8)
    ax.set_title("The proposed pipeline against the working distance", fontsize=11)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    save(fig, os.path.join(directory, "distance_curve.png"), stamp)
    return len(rows)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m dlppf.plots", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("sweep", help="figure20.png and distance_curve.png of a finished sweep")
    s.add_argument("directory")
    s.add_argument("--config", default="proposed_200", help="the configuration of Figure 20")
    a = p.parse_args(argv)
    try:
        n = figure20(a.directory, a.config)
        written = ["figure20.png"]
        if os.path.isfile(os.path.join(a.directory, "distance_curve.csv")):
            distance_curve(a.directory)
            written.append("distance_curve.png")
    except (PlotError, KeyError, ValueError, json.JSONDecodeError) as e:
        print(f"dlppf.plots: {e}", file=sys.stderr)
        return 2
    print(f"dlppf.plots: wrote {', '.join(written)} under {a.directory} ({n} samples in Figure 20)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
