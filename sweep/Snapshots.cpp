#include "Snapshots.h"


#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <regex>
#include <sstream>
#include <system_error>

#include "AtomicFile.h"
#include "Hdf5.h"
#include "ResultsTree.h"

namespace segsweep {

namespace fs = std::filesystem;
using hdf5::Node;
using hdf5::Where;

namespace {

constexpr const char* format_attribute = "segsweep_format";
constexpr const char* format_value = "snapshot";
constexpr int schema_version = 1;
constexpr const char* index_name = "snapshots.xdmf";

// ---- writing, without timestamps -------------------------------------------

// HDF5 stamps every object header with its creation and modification time by
// default; a frame must depend on the state alone.
hdf5::PropertyList untimed(hid_t property_class, const Where& where) {
  hdf5::PropertyList list(H5Pcreate(property_class), where, "creating properties for");
  hdf5::check(H5Pset_obj_track_times(list.get(), false), where, "switching off timestamps of");
  return list;
}

// A dataset of `rows` values, or of rows x columns values when columns > 0.
template <class T>
void write_dataset(const hdf5::File& file, const Where& file_where, const std::string& name, const T* values,
                   hsize_t rows, hsize_t columns = 0) {
  const Where where{file_where.file, "/" + name};
  const hsize_t dims[2] = {rows, columns};
  hdf5::Dataspace space(H5Screate_simple(columns > 0 ? 2 : 1, dims, nullptr), where, "creating dataspace for");
  const hdf5::PropertyList properties = untimed(H5P_DATASET_CREATE, where);
  hdf5::Dataset dataset(H5Dcreate2(file.get(), name.c_str(), hdf5::native_type<T>(), space.get(), H5P_DEFAULT,
                                   properties.get(), H5P_DEFAULT),
                        where, "creating dataset");
  if (rows > 0)
    hdf5::check(H5Dwrite(dataset.get(), hdf5::native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values), where,
                "writing");
}

std::vector<double> interleaved(const Vec3Array& a) {
  std::vector<double> out(3 * a.size());
  for (std::size_t i = 0; i < a.size(); ++i) out[3 * i] = a.x[i], out[3 * i + 1] = a.y[i], out[3 * i + 2] = a.z[i];
  return out;
}


// ---- reading ----------------------------------------------------------------

hdf5::File open_for_reading(const fs::path& file) {
  hdf5::silence_errors();
  if (!fs::exists(file)) throw hdf5::Error(file, "missing");
  const hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) throw hdf5::Error(file, "truncated, corrupt or not an HDF5 file (HDF5: " + hdf5::innermost_error() + ")");
  return hdf5::File(id, {file, "/"}, "opening");
}

// Rows x columns values of exactly type T (columns 0: one-dimensional).
template <class T>
std::vector<T> read_dataset(const hdf5::File& file, const fs::path& path, const std::string& name, hsize_t rows,
                            hsize_t columns = 0) {
  const Where where{path, "/" + name};
  hdf5::Dataset dataset(H5Dopen2(file.get(), name.c_str(), H5P_DEFAULT), where, "opening dataset");
  hdf5::Datatype type(H5Dget_type(dataset.get()), where, "reading the type of");
  if (hdf5::check(H5Tequal(type.get(), hdf5::native_type<T>()), where, "comparing the type of") == 0)
    throw hdf5::Error(path, where.object + " is stored with another number type than a snapshot has");
  hdf5::Dataspace space(H5Dget_space(dataset.get()), where, "reading the shape of");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 0};
  if (rank == (columns > 0 ? 2 : 1)) hdf5::check(H5Sget_simple_extent_dims(space.get(), dims, nullptr), where, "reading the size of");
  if (rank != (columns > 0 ? 2 : 1) || dims[0] != rows || (columns > 0 && dims[1] != columns))
    throw hdf5::Error(path, where.object + " does not have the shape " + std::to_string(rows) +
                                (columns > 0 ? " x " + std::to_string(columns) : std::string()) +
                                " of a frame of this many particles");
  std::vector<T> values(columns > 0 ? rows * columns : rows);
  if (!values.empty())
    hdf5::check(H5Dread(dataset.get(), hdf5::native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), where,
                "reading");
  return values;
}

double read_double_attribute(const hdf5::File& file, const fs::path& path, const std::string& name) {
  const Where where{path, "attribute /" + name};
  hdf5::Attribute attribute(H5Aopen_by_name(file.get(), "/", name.c_str(), H5P_DEFAULT, H5P_DEFAULT), where,
                            "opening");
  double value = 0;
  hdf5::check(H5Aread(attribute.get(), H5T_NATIVE_DOUBLE, &value), where, "reading");
  return value;
}

struct FrameHeader {
  std::int64_t step = 0;
  double time = 0;
  std::size_t particle_count = 0, grain_count = 0;
};

FrameHeader read_header(const hdf5::File& file, const fs::path& path) {
  const Node root = Node::root(file, path);
  if (!root.has_attribute(format_attribute) || root.read_string_attribute(format_attribute) != format_value)
    throw hdf5::Error(path, "not a segsweep snapshot (no segsweep_format = \"snapshot\")");
  if (root.read_int_attribute("schema_version") != schema_version)
    throw hdf5::Error(path, "snapshot schema " + std::to_string(root.read_int_attribute("schema_version")) +
                                ", this segsweep reads schema " + std::to_string(schema_version));
  FrameHeader header;
  header.step = root.read_int_attribute("step");
  header.time = read_double_attribute(file, path, "time");
  const std::int64_t particles = root.read_int_attribute("particle_count");
  const std::int64_t grains = root.read_int_attribute("grain_count");
  if (particles < 0 || grains < 0 || grains > particles)
    throw hdf5::Error(path, "inconsistent counts: " + std::to_string(grains) + " grains of " +
                                std::to_string(particles) + " particles");
  header.particle_count = std::size_t(particles), header.grain_count = std::size_t(grains);
  return header;
}

// ---- the index --------------------------------------------------------------

// The shortest text that reads back as the same double.
std::string exact(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

std::string data_item(const std::string& file, const std::string& dataset, std::size_t rows, int columns,
                      const char* number_type, int precision) {
  std::ostringstream out;
  out << "<DataItem Dimensions=\"" << rows << (columns > 0 ? " " + std::to_string(columns) : std::string())
      << "\" NumberType=\"" << number_type << "\" Precision=\"" << precision << "\" Format=\"HDF\">" << file << ":/"
      << dataset << "</DataItem>";
  return out.str();
}

std::string grid(const std::string& name, const FrameHeader& h) {
  const std::string file = name + ".h5";
  const std::size_t n = h.particle_count;
  std::ostringstream out;
  const char* in = "        ";
  out << "      <Grid Name=\"" << name << "\" GridType=\"Uniform\">\n"
      << in << "<Time Value=\"" << exact(h.time) << "\"/>\n"
      << in << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">\n"
      << in << "  " << data_item(file, "id", n, 0, "Int", 4) << "\n"
      << in << "</Topology>\n"
      << in << "<Geometry GeometryType=\"XYZ\">\n"
      << in << "  " << data_item(file, "position", n, 3, "Float", 8) << "\n"
      << in << "</Geometry>\n";
  auto attribute = [&](const char* attr, const char* kind, int columns, const char* number_type, int precision) {
    out << in << "<Attribute Name=\"" << attr << "\" AttributeType=\"" << kind << "\" Center=\"Node\">\n"
        << in << "  " << data_item(file, attr, n, columns, number_type, precision) << "\n"
        << in << "</Attribute>\n";
  };
  attribute("radius", "Scalar", 0, "Float", 8);
  attribute("velocity", "Vector", 3, "Float", 8);
  attribute("height", "Scalar", 0, "Float", 8);
  attribute("intruder", "Scalar", 0, "Int", 4);
  attribute("id", "Scalar", 0, "Int", 4);
  out << "      </Grid>\n";
  return out.str();
}

}  // namespace

fs::path snapshot_folder(const fs::path& job_folder) { return job_folder / "snapshots"; }

fs::path snapshot_file(const fs::path& job_folder, std::int64_t step) {
  char name[40];
  std::snprintf(name, sizeof name, "frame_%012lld.h5", static_cast<long long>(step));
  return snapshot_folder(job_folder) / name;
}

fs::path snapshot_index_file(const fs::path& job_folder) { return snapshot_folder(job_folder) / index_name; }

void write_snapshot(const fs::path& job_folder, const Simulation& sim) {
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  const double floor_z = sim.wall().z;
  const fs::path file = snapshot_file(job_folder, sim.step());
  const fs::path temporary = fs::path(file) += ".tmp";
  fs::create_directories(file.parent_path());

  std::vector<double> height(n);
  std::vector<int> intruder(n), id(n);
  for (std::size_t i = 0; i < n; ++i) {
    height[i] = p.position.z[i] - floor_z;
    intruder[i] = i >= p.grain_count ? 1 : 0;
    id[i] = int(i);
  }
  {
    hdf5::silence_errors();
    const Where where{temporary, "/"};
    const hdf5::PropertyList creation = untimed(H5P_FILE_CREATE, where);
    hdf5::File h5(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, creation.get(), H5P_DEFAULT), where, "creating");
    {
      const Node root = Node::root(h5, temporary);
      root.write_string_attribute(format_attribute, format_value);
      root.write_attribute("schema_version", schema_version);
      root.write_attribute("step", sim.step());
      root.write_attribute("particle_count", std::int64_t(n));
      root.write_attribute("grain_count", std::int64_t(p.grain_count));
      for (const auto& [name, value] : {std::pair<const char*, double>{"time", sim.time()}, {"floor_z", floor_z}}) {
        const Where at{temporary, std::string("attribute /") + name};
        hdf5::Dataspace space(H5Screate(H5S_SCALAR), at, "creating dataspace for");
        hdf5::Attribute attribute(H5Acreate_by_name(h5.get(), "/", name, H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT,
                                                    H5P_DEFAULT, H5P_DEFAULT),
                                  at, "creating");
        hdf5::check(H5Awrite(attribute.get(), H5T_NATIVE_DOUBLE, &value), at, "writing");
      }
      const std::vector<double> position = interleaved(p.position), velocity = interleaved(p.velocity);
      write_dataset(h5, where, "position", position.data(), n, 3);
      write_dataset(h5, where, "velocity", velocity.data(), n, 3);
      write_dataset(h5, where, "radius", p.radius.data(), n);
      write_dataset(h5, where, "height", height.data(), n);
      write_dataset(h5, where, "intruder", intruder.data(), n);
      write_dataset(h5, where, "id", id.data(), n);
    }
    h5.close(where);
  }
  commit_file(temporary, file);
}

SnapshotFrame read_snapshot(const fs::path& frame_file) {
  const hdf5::File file = open_for_reading(frame_file);
  const FrameHeader h = read_header(file, frame_file);
  SnapshotFrame frame;
  frame.step = h.step, frame.time = h.time, frame.grain_count = h.grain_count;
  frame.floor_z = read_double_attribute(file, frame_file, "floor_z");
  const std::size_t n = h.particle_count;
  auto split = [&](const std::string& name, Vec3Array& out) {
    const std::vector<double> values = read_dataset<double>(file, frame_file, name, n, 3);
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) out.x[i] = values[3 * i], out.y[i] = values[3 * i + 1], out.z[i] = values[3 * i + 2];
  };
  split("position", frame.position);
  split("velocity", frame.velocity);
  frame.radius = read_dataset<double>(file, frame_file, "radius", n);
  frame.height = read_dataset<double>(file, frame_file, "height", n);
  frame.intruder = read_dataset<int>(file, frame_file, "intruder", n);
  frame.id = read_dataset<int>(file, frame_file, "id", n);
  return frame;
}

SnapshotIndex write_snapshot_index(const fs::path& job_folder) {
  const fs::path folder = snapshot_folder(job_folder);
  SnapshotIndex index{snapshot_index_file(job_folder), 0, {}};
  static const std::regex frame_name(R"(frame_(\d{12})\.h5)");
  std::vector<std::pair<std::int64_t, std::string>> names;  // step, stem
  if (fs::is_directory(folder)) {
    for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
      const std::string name = entry.path().filename().string();
      std::smatch match;
      if (entry.is_regular_file() && std::regex_match(name, match, frame_name))
        names.emplace_back(std::stoll(match[1].str()), entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());

  std::ostringstream grids;
  for (const auto& [step, stem] : names) {
    const fs::path path = folder / (stem + ".h5");
    try {
      const hdf5::File file = open_for_reading(path);
      const FrameHeader header = read_header(file, path);
      if (header.step != step)
        throw hdf5::Error(path, "holds step " + std::to_string(header.step) + ", not the step its name says");
      grids << grid(stem, header);
      ++index.frames;
    } catch (const hdf5::Error& e) {
      index.skipped.push_back(e.what());
    }
  }
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
      << "<!-- segsweep snapshots: " << index.frames << " frame(s). Regenerated from the frame_*.h5 files present; "
      << "open in ParaView (XDMF Reader). -->\n"
      << "<Xdmf Version=\"3.0\">\n"
      << "  <Domain>\n"
      << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n"
      << grids.str() << "    </Grid>\n"
      << "  </Domain>\n"
      << "</Xdmf>\n";
  fs::create_directories(folder);
  write_file_atomically(index.file, xml.str());
  return index;
}

}  // namespace segsweep
