#!/usr/bin/python3
"""Checks a segsweep snapshots.xdmf with real readers: the XML parser, meshio's
XDMF TimeSeriesReader (Debian python3-meshio) and h5py. Exit 0 and a line
"meshio read N frames" when all agrees, else a message and exit 1.

    check_snapshots.py snapshots.xdmf --frames 3 --particles 51 --intruders 1 [--times t0 t1 ...]
"""
import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np


def fail(message):
    print("check_snapshots: " + message)
    sys.exit(1)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("index")
    parser.add_argument("--frames", type=int, required=True)
    parser.add_argument("--particles", type=int, required=True)
    parser.add_argument("--intruders", type=int, required=True)
    parser.add_argument("--times", type=float, nargs="*", default=None)
    args = parser.parse_args()
    index = Path(args.index)

    # Well-formed XML of the expected shape.
    root = ET.parse(index).getroot()
    if root.tag != "Xdmf" or root.get("Version") != "3.0":
        fail(f"root element {root.tag} version {root.get('Version')}, expected Xdmf 3.0")
    collection = root.find("Domain/Grid")
    if collection is None or collection.get("CollectionType") != "Temporal":
        fail("no temporal collection under Domain")
    grids = collection.findall("Grid")
    if len(grids) != args.frames:
        fail(f"{len(grids)} grids listed, expected {args.frames}")

    try:
        import meshio
    except ImportError:
        fail("meshio is not installed for /usr/bin/python3: apt-get install python3-meshio")

    with meshio.xdmf.TimeSeriesReader(str(index)) as reader:
        if reader.num_steps != args.frames:
            fail(f"meshio sees {reader.num_steps} steps, expected {args.frames}")
        points, cells = reader.read_points_cells()
        if points.shape != (args.particles, 3):
            fail(f"points of shape {points.shape}")
        if len(cells) != 1 or cells[0].type != "vertex" or len(cells[0].data) != args.particles:
            fail(f"cells {cells}: expected one vertex cell per particle")
        times = []
        for k in range(reader.num_steps):
            t, point_data, _ = reader.read_data(k)
            times.append(t)
            # meshio takes the geometry of the first grid only (a fixed mesh):
            # point it at grid k to read that frame's positions the same way.
            reader.mesh_grid = reader.collection[k]
            points_k, _ = reader.read_points_cells()
            frame = index.parent / (grids[k].get("Name") + ".h5")
            with h5py.File(frame, "r") as h5:
                if h5.attrs["segsweep_format"] not in (b"snapshot", "snapshot"):
                    fail(f"{frame}: segsweep_format {h5.attrs['segsweep_format']!r}")
                if float(h5.attrs["time"]) != t:
                    fail(f"{frame}: time {h5.attrs['time']} in the file, {t} in the index")
                if not np.array_equal(points_k, h5["position"][()]):
                    fail(f"{frame}: positions differ between meshio and h5py")
                for name, shape in (("radius", (args.particles,)), ("velocity", (args.particles, 3)),
                                    ("height", (args.particles,)), ("intruder", (args.particles,)),
                                    ("id", (args.particles,))):
                    if name not in point_data:
                        fail(f"frame {k}: attribute {name} missing ({sorted(point_data)})")
                    if point_data[name].shape != shape:
                        fail(f"frame {k}: {name} of shape {point_data[name].shape}, expected {shape}")
                    if not np.array_equal(point_data[name], h5[name][()]):
                        fail(f"frame {k}: {name} differs between meshio and h5py")
                height = points_k[:, 2] - float(h5.attrs["floor_z"])
                if not np.array_equal(point_data["height"], height):
                    fail(f"frame {k}: height is not z - floor_z")
            if int(point_data["intruder"].sum()) != args.intruders:
                fail(f"frame {k}: {point_data['intruder'].sum()} intruders, expected {args.intruders}")
            if np.any(point_data["radius"] <= 0):
                fail(f"frame {k}: non-positive radius")
        if times != sorted(times) or len(set(times)) != len(times):
            fail(f"times not increasing: {times}")
        if args.times is not None and not np.allclose(times, args.times, rtol=1e-12, atol=0):
            fail(f"times {times}, expected {args.times}")
    print(f"meshio read {args.frames} frames of {args.particles} particles, times {times}")


if __name__ == "__main__":
    main()
