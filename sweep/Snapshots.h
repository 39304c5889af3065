#pragma once
// Snapshots: the "video" of a job, frames of every particle that ParaView
// opens directly (File > Open snapshots.xdmf, reader "XDMF Reader"; show the
// points with the "Point Gaussian" representation, scale by "radius").
//
// Layout, under a job's folder:
//   snapshots/frame_<step, 12 digits>.h5   one frame, written atomically (tmp + rename)
//   snapshots/snapshots.xdmf               XDMF 3 index: a temporal collection of
//                                          Polyvertex grids, one per frame present
//
// A frame (schema 1), N particles, small grains first and intruders last as in
// Particles:
//   /                 attributes segsweep_format = "snapshot", schema_version = 1,
//                     step, time [s], floor_z [m] (container floor z_bottom(t)),
//                     particle_count, grain_count
//   /position         N x 3 float64 [m], x y z in the lab frame
//   /velocity         N x 3 float64 [m/s]
//   /radius           N float64 [m]
//   /height           N float64 [m], z - floor_z (DESIGN §2 heights)
//   /intruder         N int32, 1 for intruders, 0 for small grains
//   /id               N int32, the particle index 0..N-1 (also the Polyvertex
//                     connectivity: one vertex cell per particle)
//
// A frame depends only on the simulation state, and the file carries no
// timestamps, so a frame rewritten after a resume (the trajectory is bitwise
// reproducible) is the same file byte for byte.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "Particles.h"
#include "Simulation.h"

namespace segsweep {

// <job folder>/snapshots
std::filesystem::path snapshot_folder(const std::filesystem::path& job_folder);
// <job folder>/snapshots/frame_<step, zero-padded to 12 digits>.h5
std::filesystem::path snapshot_file(const std::filesystem::path& job_folder, std::int64_t step);
// <job folder>/snapshots/snapshots.xdmf
std::filesystem::path snapshot_index_file(const std::filesystem::path& job_folder);

// Writes the frame of the simulation's current step into <job folder>/snapshots/
// (created if needed): <frame>.tmp, fsync, rename over any earlier frame of the
// same step. Throws hdf5::Error or std::filesystem::filesystem_error naming the file.
void write_snapshot(const std::filesystem::path& job_folder, const Simulation& sim);

struct SnapshotIndex {
  std::filesystem::path file;         // the index written
  std::size_t frames = 0;             // frames listed
  std::vector<std::string> skipped;   // frames that could not be read, with the reason
};

// Scans <job folder>/snapshots/ for frame_<step>.h5 (ignoring *.tmp), reads
// each frame's step, time and particle count, and (re)writes snapshots.xdmf
// atomically, listing the frames in step order. An unreadable frame is left
// out and reported in `skipped`, never deleted. Without frames, writes an
// index with an empty collection.
SnapshotIndex write_snapshot_index(const std::filesystem::path& job_folder);

// One frame read back (tests, tools).
struct SnapshotFrame {
  std::int64_t step = 0;
  double time = 0;
  double floor_z = 0;
  std::size_t grain_count = 0;
  Vec3Array position, velocity;
  std::vector<double> radius, height;
  std::vector<int> intruder, id;
  std::size_t size() const { return radius.size(); }
};

// Throws hdf5::Error naming the file when it is missing, not a segsweep
// snapshot, of another schema or inconsistent.
SnapshotFrame read_snapshot(const std::filesystem::path& frame_file);

}  // namespace segsweep
