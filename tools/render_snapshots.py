#!/usr/bin/python3
"""Renders the snapshot frames of one job as side views (x against height
above the floor, every sphere drawn to scale, the intruder in red, grains
shaded by depth y), and optionally a movie.

    /usr/bin/python3 tools/render_snapshots.py <job folder> [--out DIR] [--every K] [--movie] [--fps N]

<job folder> is results/<name>/jobs/<label>__<id> (its snapshots/ folder holds
frame_<step>.h5, written by segsweep) or that snapshots/ folder itself.
PNGs go to <job folder>/render/ by default, frame_<step>.png, 600 x 800 px.
--movie adds movie.mp4 when ffmpeg is installed (Debian package ffmpeg), else
movie.gif through Pillow (python3-pil), else says so and keeps the PNGs.
"""
import argparse
import json
import re
import shutil
import sys
from pathlib import Path

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

DPI = 100
SIZE = (6.0, 8.0)  # 600 x 800 px (even, as H.264 needs)
FRAME = re.compile(r"frame_(\d{12})\.h5$")


class RenderError(Exception):
    pass


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def locate(folder):
    """(job folder, snapshots folder) for either of them given."""
    folder = Path(folder)
    if not folder.is_dir():
        raise RenderError(f"{folder}: no such folder")
    if (folder / "snapshots").is_dir():
        return folder, folder / "snapshots"
    if any(FRAME.match(p.name) for p in folder.iterdir()):
        return folder.parent, folder
    raise RenderError(f"{folder}: no snapshots (no snapshots/frame_<step>.h5); set run.snapshot_interval in the spec")


def read_frame(path):
    with h5py.File(path, "r") as h5:
        if text(h5.attrs.get("segsweep_format", b"")) != "snapshot":
            raise RenderError(f"{path}: not a segsweep snapshot")
        return {
            "step": int(h5.attrs["step"]),
            "time": float(h5.attrs["time"]),
            "floor_z": float(h5.attrs["floor_z"]),
            "position": h5["position"][()],
            "radius": h5["radius"][()],
            "intruder": h5["intruder"][()].astype(bool),
        }


def container_of(job_folder):
    """(kind, half width [m]) from job.h5 or params.json, if present."""
    scene = None
    params = job_folder / "params.json"
    if params.exists():
        scene = json.loads(params.read_text()).get("scene")
    elif (job_folder / "job.h5").exists():
        with h5py.File(job_folder / "job.h5", "r") as h5:
            scene = json.loads(text(h5["parameters"][()])).get("scene")
    if not scene:
        return None, None
    c = scene.get("container", {})
    kind = c.get("kind")
    if kind == "cylinder":
        return kind, c.get("radius")
    if kind == "periodic_box":
        return kind, 0.5 * c.get("side", 0)
    return kind, None


def render(job_folder, snapshots, out, every, movie, fps):
    files = sorted(p for p in snapshots.iterdir() if FRAME.match(p.name))[::every]
    if not files:
        raise RenderError(f"{snapshots}: no frame_<step>.h5 files")
    kind, half = container_of(job_folder)
    frames = [read_frame(f) for f in files]
    mm = 1e3
    xmax = max(np.max(np.abs(f["position"][:, 0]) + f["radius"]) for f in frames)
    if half:
        xmax = max(xmax, half)
    zmax = max(np.max(f["position"][:, 2] - f["floor_z"] + f["radius"]) for f in frames)
    ymax = max(np.max(np.abs(f["position"][:, 1])) for f in frames) or 1.0

    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=SIZE, dpi=DPI, layout="constrained")
    writer, movie_path = None, None
    if movie:
        if animation.writers.is_available("ffmpeg") and shutil.which("ffmpeg"):
            writer, movie_path = animation.FFMpegWriter(fps=fps, codec="libx264",
                                                        extra_args=["-pix_fmt", "yuv420p"]), out / "movie.mp4"
        else:
            try:
                import PIL  # noqa: F401
                writer, movie_path = animation.PillowWriter(fps=fps), out / "movie.gif"
            except ImportError:
                print("render: neither ffmpeg nor Pillow is installed (Debian ffmpeg or python3-pil); PNGs only")
    written = []
    label = job_folder.name.rsplit("__", 1)[0]
    cmap = plt.get_cmap("Blues")

    def draw(frame):
        ax.clear()
        p, r = frame["position"] * mm, frame["radius"] * mm
        height = p[:, 2] - frame["floor_z"] * mm
        # Back to front: seen from -y, the grain of smallest y is nearest and drawn last.
        order = np.argsort(-p[:, 1])
        small = order[~frame["intruder"][order]]
        big = order[frame["intruder"][order]]
        depth = 0.35 + 0.45 * (1 - (p[small, 1] / (ymax * mm) + 1) / 2)
        for index, colours in ((small, cmap(depth)), (big, "#d62728")):
            if len(index) == 0:
                continue
            ax.add_collection(EllipseCollection(2 * r[index], 2 * r[index], np.zeros(len(index)), units="xy",
                                                offsets=np.column_stack([p[index, 0], height[index]]),
                                                offset_transform=ax.transData, facecolors=colours,
                                                edgecolors="k", linewidths=0.3))
        if half:
            for side in (-1, 1):
                ax.axvline(side * half * mm, color="0.3", lw=1.5)
        ax.axhline(0, color="0.3", lw=2)
        ax.set_xlim(-xmax * mm * 1.02, xmax * mm * 1.02)
        ax.set_ylim(-0.5, zmax * mm * 1.05)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("height above the floor [mm]")
        ax.set_title(f"{label}\nt = {frame['time']:.4f} s (step {frame['step']}), floor at "
                     f"{round(frame['floor_z'] * mm, 2) + 0.0:+.2f} mm", fontsize=9)

    def frames_out():
        for frame in frames:
            draw(frame)
            path = out / f"frame_{frame['step']:012d}.png"
            fig.savefig(path, dpi=DPI)
            written.append(path)
            yield

    if writer is not None:
        with writer.saving(fig, str(movie_path), DPI):
            for _ in frames_out():
                writer.grab_frame()
        written.append(movie_path)
    else:
        for _ in frames_out():
            pass
    plt.close(fig)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("job", type=Path, help="a job folder (results/<name>/jobs/<label>__<id>) or its snapshots/")
    parser.add_argument("--out", type=Path, help="where to write (default: <job folder>/render)")
    parser.add_argument("--every", type=int, default=1, help="render every K-th frame (default 1)")
    parser.add_argument("--movie", action="store_true", help="also write movie.mp4 (ffmpeg) or movie.gif (Pillow)")
    parser.add_argument("--fps", type=int, default=10, help="movie frames per second (default 10)")
    args = parser.parse_args(argv)
    if args.every < 1:
        parser.error("--every must be at least 1")
    try:
        job_folder, snapshots = locate(args.job)
        out = args.out if args.out else job_folder / "render"
        written = render(job_folder, snapshots, out, args.every, args.movie, args.fps)
    except RenderError as e:
        print(f"render: {e}", file=sys.stderr)
        return 1
    pngs = [p for p in written if p.suffix == ".png"]
    print(f"render: {len(pngs)} frame(s) in {pngs[0].parent}" if pngs else "render: no frames")
    for p in written:
        if p.suffix != ".png":
            print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
