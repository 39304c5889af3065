#!/usr/bin/env python3
"""Error against cost of the accuracy study (segsweep accuracy): the Pareto fronts.

Usage: /usr/bin/python3 tools/plot_accuracy.py results/accuracy/accuracy.csv results/accuracy/accuracy.png

Log-log panels, cost per simulated second on x:
  collisions  - relative restitution error, one series per collision and integrator;
  elastic bed - |energy drift| per simulated second (relative to the initial kinetic energy);
  shaken      - RMS error of z_ave and z_big over the short horizon (mean grain radii), with the
                chaos floor (the reference rerun with one grain moved by 1 nm) as grey lines.
Unstable runs are drawn as crosses at the top of their panel. Each point is labelled with dt in µs.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MARKERS = {"gear": "o", "verlet": "s"}


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def value(row, key):
    text = row.get(key, "")
    try:
        return float(text)
    except ValueError:
        return None


def series(rows, kind, metric):
    out = {}
    for r in rows:
        if r["case"] != kind:
            continue
        key = (r["name"], r["integrator"])
        out.setdefault(key, []).append(r)
    return out


def panel(ax, rows, kind, metrics, title, ylabel):
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    groups = series(rows, kind, metrics[0])
    names = sorted({name for name, _ in groups})
    top = 0
    unstable = []
    for (name, integrator), rs in sorted(groups.items()):
        for m_index, metric in enumerate(metrics):
            xs, ys, dts = [], [], []
            for r in sorted(rs, key=lambda r: float(r["dt"])):
                cost = value(r, "cost_per_simulated_second")
                if r["stable"] != "true":
                    unstable.append((cost, integrator))
                    continue
                y = value(r, metric)
                if y is None or y <= 0 or cost is None:
                    continue
                xs.append(cost), ys.append(y), dts.append(float(r["dt"]))
            if not xs:
                continue
            top = max(top, max(ys))
            color = colors[(names.index(name) * len(metrics) + m_index) % len(colors)]
            label = f"{name} {integrator}" + (f" {metric.replace('_rms_error', '')}" if len(metrics) > 1 else "")
            ax.plot(xs, ys, marker=MARKERS.get(integrator, "^"), linestyle="-" if integrator == "gear" else "--",
                    color=color, label=label, markersize=5)
            for x, y, dt in zip(xs, ys, dts):
                ax.annotate(f"{dt * 1e6:g}", (x, y), textcoords="offset points", xytext=(3, 3), fontsize=6)
    for cost, integrator in unstable:
        if cost and cost > 0 and top > 0:
            ax.plot([cost], [top * 3], marker="x", color="red", linestyle="none")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall-clock s per simulated second")
    ax.set_ylabel(ylabel)
    ax.set_title(title + ("  (x: unstable)" if unstable else ""), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, loc="best")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rows = read(sys.argv[1])
    fig, axes = plt.subplots(1, 3, figsize=(18, 6))
    panel(axes[0], rows, "collision", ["restitution_error"], "binary collisions", "relative restitution error")
    panel(axes[1], rows, "elastic_box", ["abs_energy_drift_per_second"], "elastic dense bed",
          "|energy drift| per s / E_kin(0)")
    panel(axes[2], rows, "shaken", ["z_ave_rms_error_short", "z_big_rms_error_short"],
          "shaken paper scene (short horizon)", "RMS error [mean grain radii]")
    for r in rows:
        if r["case"] == "shaken_floor" and r["stable"] == "true":
            for metric, style in (("z_ave_rms_error_short", ":"), ("z_big_rms_error_short", "-.")):
                y = value(r, metric)
                if y and y > 0:
                    axes[2].axhline(y, color="gray", linestyle=style, linewidth=1,
                                    label=f"chaos floor {metric.replace('_rms_error_short', '')}")
            axes[2].legend(fontsize=6, loc="best")
    fig.suptitle("segsweep accuracy: error against cost (labels: dt in µs; solid gear, dashed verlet)")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)


if __name__ == "__main__":
    main()
