#!/usr/bin/python3
"""Plots of one sweep: time series in the style of the paper's figures and a
regime map, as PNGs in results/<name>/plots/.

    /usr/bin/python3 tools/plot.py results/<name> [--out DIR] [--include-unfinished]

Writes (sizes in pixels are fixed, so figures line up in reports):
  timeseries.png  (1200 x 720)  z_big (thick) and z_ave (thin), each averaged
                  over every period of the vibration, in layers, i.e.
                  height / <R_small> with <R_small> = (radius_min + radius_max)/2,
                  against shaking time, one colour per job; the running time
                  average of z_ave as the paper defines it,
                  (1/tau) sum_{t<=tau} z_ave(t), dashed.
  rank.png        (1200 x 540)  the intruder's rank p (mean over each period)
                  against time, with the
                  regime thresholds of the spec's analysis settings.
                  With more than 8 jobs: one pair per seed, timeseries_seed<k>.png
                  and rank_seed<k>.png.
  regime_map.png  (960 x 720)   Gamma against the other swept parameter, one marker
                  per parameter point: its shape and colour the majority regime
                  over seeds, the text "k/n seeds" how many of the finished seeds
                  agree (from summary.csv).

Jobs are those of the latest spec (manifest.json) when it exists, else every
folder under jobs/. Needs numpy, matplotlib and h5py (Debian python3-numpy,
python3-matplotlib, python3-h5py).
"""
import argparse
import csv
import json
import sys
from pathlib import Path

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

DPI = 120
TIMESERIES_SIZE = (10.0, 6.0)   # 1200 x 720 px
RANK_SIZE = (10.0, 4.5)         # 1200 x 540 px
MAP_SIZE = (8.0, 6.0)           # 960 x 720 px
MAX_JOBS_PER_FIGURE = 8

REGIMES = ["bottom", "segregated", "whale", "intermediate"]
REGIME_STYLE = {  # colour, marker
    "bottom": ("#1f77b4", "v"),
    "segregated": ("#2ca02c", "^"),
    "whale": ("#d62728", "D"),
    "intermediate": ("#ff7f0e", "o"),
}
NO_RESULT_STYLE = ("#b0b0b0", "x")
# summary.csv columns that may be the x axis of the regime map, in order of preference.
MAP_AXES = ["f [Hz]", "A [m]", "gamma_n [1/s]", "gamma_s [1/s]", "R_big [m]", "container", "wall friction"]
AXIS_LABEL = {
    "f [Hz]": "frequency f [Hz]",
    "A [m]": "amplitude A [mm]",
    "gamma_n [1/s]": r"$\gamma_n$ [1/s]",
    "gamma_s [1/s]": r"$\gamma_s$ [1/s]",
    "R_big [m]": r"intruder radius $R_{big}$ [mm]",
    "container": "container",
    "wall friction": "lateral wall friction",
}
MM_COLUMNS = {"A [m]", "R_big [m]"}


class PlotError(Exception):
    pass


# ---- reading ------------------------------------------------------------------

def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def job_folders(root):
    """(folder, label) of each job. The manifest's label is the latest spec's;
    a folder keeps the label it was made under (a job is its id)."""
    manifest = root / "manifest.json"
    if manifest.exists():
        entries = json.loads(manifest.read_text())
        return [(root / e["folder"], e["label"]) for e in entries]
    return [(p, p.name.rsplit("__", 1)[0]) for p in sorted((root / "jobs").glob("*")) if p.is_dir()]


def read_job(folder, label):
    """The job's series and parameters, or None when it has no job file."""
    file = folder / "job.h5"
    if not file.exists():
        return None
    with h5py.File(file, "r") as h5:
        if text(h5.attrs.get("segsweep_format", b"")) != "job":
            raise PlotError(f"{file}: not a segsweep job file")
        parameters = json.loads(text(h5["parameters"][()]))
        group = h5["series"]
        series = {name: np.asarray(group[name][()], dtype=float)
                  for name in ("time", "z_big", "z_ave", "rank") if name in group}
        layers = in_layers(group, parameters["scene"]["bed"])
        complete = int(h5.attrs.get("complete", 0)) == 1
    bed = parameters["scene"]["bed"]
    return {
        "folder": folder,
        "label": label,
        "complete": complete,
        "parameters": parameters,
        "seed": bed.get("seed", 1),
        "series": series,
        "layers": layers,
    }


def in_layers(group, bed):
    """z_big, z_ave and the paper's running average of z_ave in layers, as the
    job file stores them; derived here only for files written before segsweep
    stored /series/layers."""
    if "layers" in group:
        return {name: np.asarray(group["layers"][name][()], dtype=float)
                for name in ("z_big", "z_ave", "z_ave_running")}
    r = 0.5 * (bed["radius_min"] + bed["radius_max"])
    z_ave = np.asarray(group["z_ave"][()], dtype=float)
    return {"z_big": np.asarray(group["z_big"][()], dtype=float) / r, "z_ave": z_ave / r,
            "z_ave_running": np.cumsum(z_ave) / np.arange(1, len(z_ave) + 1) / r}


# ---- time series --------------------------------------------------------------

def colours(n):
    cmap = plt.get_cmap("tab10" if n <= 10 else "viridis")
    return [cmap(k if n <= 10 else k / max(n - 1, 1)) for k in range(n)]


def sort_key(job):
    run = job["parameters"]["scene"]["vibration"]
    return (run.get("frequency", 0), run.get("amplitude", 0), job["label"])


def period_means(job, values):
    """Means over each whole period of the vibration, at the periods' centres:
    sampled every millisecond, heights trace every bounce, and one curve per
    job is then a band; the paper's figures show the drift, not the bounces."""
    t = job["series"]["time"]
    vibration = job["parameters"]["scene"].get("vibration", {})
    frequency = vibration.get("frequency", 0) if job["parameters"]["scene"].get("switches", {}).get("vibration", True) else 0
    if not frequency or len(t) < 2:
        return t, values
    period = np.floor(t * frequency + 1e-9).astype(int)
    whole = period < period[-1]  # the last period may be cut short
    counts = np.bincount(period[whole])
    sums = np.bincount(period[whole], weights=values[whole])
    keep = counts > 0
    return (np.nonzero(keep)[0] + 0.5) / frequency, sums[keep] / counts[keep]


def plot_timeseries(jobs, title, path):
    fig, ax = plt.subplots(figsize=TIMESERIES_SIZE, dpi=DPI, layout="constrained")
    handles, tops = [], [1.0]
    for job, colour in zip(jobs, colours(len(jobs))):
        t, layers = job["series"]["time"], job["layers"]
        tops += [np.percentile(period_means(job, layers[name])[1], 98) for name in ("z_big", "z_ave")]
        ax.plot(*period_means(job, layers["z_big"]), color=colour, lw=2.0)
        ax.plot(*period_means(job, layers["z_ave"]), color=colour, lw=0.6, alpha=0.6)
        ax.plot(t, layers["z_ave_running"], color=colour, lw=1.4, ls="--")
        handles.append(Line2D([], [], color=colour, lw=2.0,
                              label=job["label"] + ("" if job["complete"] else " (unfinished)")))
    styles = [Line2D([], [], color="k", lw=2.0, label=r"$z_{big}$, mean over each period"),
              Line2D([], [], color="k", lw=0.6, alpha=0.6, label=r"$z_{ave}$, mean over each period"),
              Line2D([], [], color="k", lw=1.4, ls="--", label=r"$z_{ave}$ averaged over elapsed time")]
    first = ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="job")
    ax.add_artist(first)
    ax.legend(handles=styles, loc="lower left", bbox_to_anchor=(1.01, 0.0), fontsize=8)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"height / $\langle R_{small}\rangle$  [layers]")
    ax.set_title(title)
    # The first throw of a strongly shaken bed would set the scale: the
    # heights' 98th percentiles do, and the throw runs off the top.
    ax.set_ylim(0, 1.15 * max(tops))
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def plot_rank(jobs, title, path):
    fig, ax = plt.subplots(figsize=RANK_SIZE, dpi=DPI, layout="constrained")
    for job, colour in zip(jobs, colours(len(jobs))):
        ax.plot(*period_means(job, job["series"]["rank"]), color=colour, lw=1.2,
                label=job["label"] + ("" if job["complete"] else " (unfinished)"))
    analysis = jobs[0]["parameters"].get("analysis", {})
    for key, style, meaning in (("bottom_max_rank", ":", "bottom: max p below"),
                                ("segregated_mean_rank", "--", "segregated: mean p above")):
        if key in analysis:
            ax.axhline(analysis[key], color="0.4", lw=0.8, ls=style)
            ax.text(0.005, analysis[key], f"{meaning} {analysis[key]:g}", transform=ax.get_yaxis_transform(),
                    va="bottom", fontsize=7, color="0.3")
    shake = jobs[0]["parameters"].get("run", {}).get("shake_time")
    window = analysis.get("window")
    if shake and window:
        ax.axvspan(shake * (1 - window), shake, color="0.9", zorder=0, label="analysis window")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("intruder rank p")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


# ---- regime map ---------------------------------------------------------------

def as_number(value):
    try:
        return float(value)
    except ValueError:
        return None


def one_to_one(rows, a, b):
    forward, backward = {}, {}
    for r in rows:
        if forward.setdefault(r[a], r[b]) != r[b] or backward.setdefault(r[b], r[a]) != r[a]:
            return False
    return True


def map_x_column(rows):
    """The first swept column that says more than Gamma alone: varying and not
    in one-to-one correspondence with Gamma (f swept at fixed A is Gamma again)."""
    for column in MAP_AXES:
        if column in rows[0] and len({r[column] for r in rows}) > 1 and not one_to_one(rows, column, "Gamma"):
            return column
    return None


def majority(row):
    counts = {g: int(row.get(g, 0) or 0) for g in REGIMES}
    finished = sum(counts.values())
    if finished == 0:
        return None, 0, 0
    best = max(REGIMES, key=lambda g: counts[g])  # ties: the first in REGIMES
    return best, counts[best], finished


def plot_regime_map(rows, title, path):
    x_column = map_x_column(rows)
    fig, ax = plt.subplots(figsize=MAP_SIZE, dpi=DPI, layout="constrained")
    if x_column is None:
        xs = [float(r["Gamma"]) for r in rows]
        ys = [0.0] * len(rows)
        ax.set_xlabel(r"$\Gamma = 4\pi^2 f^2 A / g$")
        ax.set_yticks([])
        ax.set_ylim(-1, 1)
        # The swept quantity behind Gamma, printed under each point.
        extra = next((c for c in MAP_AXES if c in rows[0] and len({r[c] for r in rows}) > 1), None)
    else:
        # The swept values, evenly spaced in their order (sweeps are a few
        # chosen values, often far apart: 300, 600, 2500).
        values = [r[x_column] for r in rows]
        numeric = all(as_number(v) is not None for v in values)
        scale = 1e3 if x_column in MM_COLUMNS else 1.0
        categories = sorted(set(values), key=(lambda v: as_number(v)) if numeric else None)
        xs = [float(categories.index(v)) for v in values]
        ax.set_xticks(range(len(categories)),
                      [f"{as_number(v) * scale:g}" if numeric else v for v in categories])
        ax.set_xlim(-0.6, len(categories) - 0.4)
        ys = [float(r["Gamma"]) for r in rows]
        ax.set_xlabel(AXIS_LABEL.get(x_column, x_column))
        ax.set_ylabel(r"$\Gamma = 4\pi^2 f^2 A / g$")
        extra = None
    # Points that share a position (other parameters differ) are spread sideways.
    seen = {}
    span = ((max(xs) - min(xs)) or 1.0) if x_column is None else 1.0  # categorical x: unit spacing
    used = set()
    for x, y, row in zip(xs, ys, rows):
        k = seen.get((x, y), 0)
        seen[(x, y)] = k + 1
        x_shown = x + 0.03 * span * k
        regime, agree, finished = majority(row)
        colour, marker = REGIME_STYLE[regime] if regime else NO_RESULT_STYLE
        used.add(regime)
        edge = {"edgecolors": "k", "linewidths": 0.6} if regime else {"linewidths": 1.5}
        ax.scatter([x_shown], [y], s=110, c=[colour], marker=marker, zorder=3, **edge)
        note = f"{agree}/{finished} seeds" if finished else "no finished seed"
        if extra:
            note += f"\n{extra.split(' ')[0]}={row[extra]}"
        ax.annotate(note, (x_shown, y), xytext=(7, 5), textcoords="offset points", fontsize=8)
    handles = [Line2D([], [], ls="", marker=REGIME_STYLE[g][1], color=REGIME_STYLE[g][0], markeredgecolor="k",
                      markersize=9, label=g) for g in REGIMES]
    if None in used:
        handles.append(Line2D([], [], ls="", marker=NO_RESULT_STYLE[1], color=NO_RESULT_STYLE[0], markersize=9,
                              label="no finished seed"))
    ax.legend(handles=handles, title="majority regime", loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9)
    ax.margins(y=0.12)
    if x_column is None:
        ax.margins(x=0.15)
    ax.grid(alpha=0.3)
    ax.set_title(title)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


# ---- main ---------------------------------------------------------------------

def make_plots(root, out, include_unfinished=False):
    if not root.is_dir():
        raise PlotError(f"{root}: no such folder (expected results/<name>)")
    if not (root / "jobs").is_dir():
        raise PlotError(f"{root}: not a segsweep results folder (no jobs/); run a spec first: segsweep run SPEC")
    jobs, unfinished = [], 0
    for folder, label in job_folders(root):
        job = read_job(folder, label)
        if job is None:
            continue
        if not job["complete"]:
            unfinished += 1
            if not include_unfinished:
                continue
        if len(job["series"].get("time", [])) == 0:
            continue
        jobs.append(job)
    finished = sum(j["complete"] for j in jobs)
    if finished == 0:
        raise PlotError(f"{root}: no finished jobs to plot ({unfinished} unfinished); "
                        f"run or resume the sweep first (segsweep run / segsweep resume {root})")
    if unfinished and not include_unfinished:
        print(f"plot: {unfinished} unfinished job(s) left out (--include-unfinished shows them)")
    out.mkdir(parents=True, exist_ok=True)
    jobs.sort(key=sort_key)
    written = []
    name = root.name
    if len(jobs) <= MAX_JOBS_PER_FIGURE:
        groups = [("", f"{name}: {len(jobs)} job(s)", jobs)]
    else:
        seeds = sorted({j["seed"] for j in jobs})
        groups = [(f"_seed{s}", f"{name}: seed {s}", [j for j in jobs if j["seed"] == s]) for s in seeds]
    for suffix, title, group in groups:
        path = out / f"timeseries{suffix}.png"
        plot_timeseries(group, title + r" — $z_{big}$, $z_{ave}$", path)
        written.append(path)
        path = out / f"rank{suffix}.png"
        plot_rank(group, title + " — intruder rank p", path)
        written.append(path)

    summary = root / "summary.csv"
    if summary.exists():
        with open(summary, newline="") as f:
            rows = list(csv.DictReader(f))
        if rows and "Gamma" in rows[0]:
            path = out / "regime_map.png"
            plot_regime_map(rows, f"{name}: regimes over seeds", path)
            written.append(path)
        else:
            print(f"plot: {summary} has no rows with a Gamma column; regime map skipped")
    else:
        print(f"plot: {summary} not found (segsweep run writes it at the end); regime map skipped")
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", type=Path, help="results/<name>, a sweep's results folder")
    parser.add_argument("--out", type=Path, help="where to write the PNGs (default: results/<name>/plots)")
    parser.add_argument("--include-unfinished", action="store_true",
                        help="also draw the series of jobs that have not finished (marked so)")
    args = parser.parse_args(argv)
    out = args.out if args.out else args.results / "plots"
    try:
        for path in make_plots(args.results, out, args.include_unfinished):
            print(path)
    except PlotError as e:
        print(f"plot: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
