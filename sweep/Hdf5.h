#pragma once
// Thin RAII guards over HDF5's C API and checked calls. HDF5 would print its
// error stack to stderr and return -1; here every failure becomes an
// hdf5::Error naming the file, the object and HDF5's own reason, so a user
// reads one line saying which file is bad and why.

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace segsweep::hdf5 {

class Error : public std::runtime_error {
 public:
  Error(const std::filesystem::path& file, std::string detail)
      : std::runtime_error(file.string() + ": " + detail), file_(file), detail_(std::move(detail)) {}
  const std::filesystem::path& file() const { return file_; }
  const std::string& detail() const { return detail_; }  // what is wrong, without the file name

 private:
  std::filesystem::path file_;
  std::string detail_;
};

// The thread-safe build keeps the printing switch per thread, so every entry
// point calls this rather than relying on one call at start-up.
inline void silence_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The innermost entry of HDF5's error stack names the actual cause
// ("file signature not found", "truncated file: eof = ..."); the outer ones
// only repeat "unable to open file".
inline std::string innermost_error() {
  std::string reason = "unknown HDF5 error";
  auto take_first = [](unsigned n, const H5E_error2_t* entry, void* out) -> herr_t {
    if (n == 0 && entry->desc) *static_cast<std::string*>(out) = entry->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, take_first, &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason;
}

// Which object a call concerns, for messages.
struct Where {
  std::filesystem::path file;
  std::string object;  // path inside the file, e.g. "/series/time"
};

template <class Result>
Result check(Result result, const Where& where, std::string_view action) {
  if (result < 0) throw Error(where.file, std::string(action) + " " + where.object + ": " + innermost_error());
  return result;
}

// Owns one hid_t and closes it with the matching H5?close.
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle(hid_t id, const Where& where, std::string_view action) : id_(check(id, where, action)) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& other) noexcept {
    std::swap(id_, other.id_);
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id_ >= 0) Close(id_);
  }

  hid_t get() const { return id_; }
  // Closing a file writes its metadata: a writer must see that fail.
  void close(const Where& where) { check(Close(std::exchange(id_, H5I_INVALID_HID)), where, "closing"); }

 private:
  hid_t id_;
};

using File = Handle<H5Fclose>;
using Group = Handle<H5Gclose>;
using Dataset = Handle<H5Dclose>;
using Dataspace = Handle<H5Sclose>;
using Datatype = Handle<H5Tclose>;
using PropertyList = Handle<H5Pclose>;
using Attribute = Handle<H5Aclose>;

inline File create_file(const std::filesystem::path& path) {
  silence_errors();
  return File(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), {path, "/"}, "creating");
}

template <class T>
hid_t native_type();
template <>
inline hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <>
inline hid_t native_type<int>() { return H5T_NATIVE_INT; }

// How a 1-D dataset is laid out: a time series grows, a state is written once.
enum class Extent { fixed, extendible };

// A group (the root group stands for the file) and the datasets, groups and
// attributes inside it.
class Node {
 public:
  static Node root(const File& file, const std::filesystem::path& path) {
    Where where{path, "/"};
    return Node(Group(H5Gopen2(file.get(), "/", H5P_DEFAULT), where, "opening group"), where);
  }

  Node create_group(const std::string& name) const {
    Where child = inside(name);
    return Node(Group(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), child,
                      "creating group"), child);
  }
  Node open_group(const std::string& name) const {
    Where child = inside(name);
    return Node(Group(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), child, "opening group"), child);
  }

  bool has(const std::string& name) const {
    return check(H5Lexists(id(), name.c_str(), H5P_DEFAULT), inside(name), "looking up") > 0;
  }
  bool has_attribute(const std::string& name) const {
    return check(H5Aexists(id(), name.c_str()), attribute(name), "looking up") > 0;
  }
  const Where& where() const { return where_; }
  Where inside(const std::string& name) const {
    return {where_.file, (where_.object == "/" ? "/" : where_.object + "/") + name};
  }

  // Any contiguous array: a std::vector, or the engine's AlignedArray.
  template <class Values>
  void write_array(const std::string& name, const Values& values, Extent extent) const {
    using T = typename Values::value_type;
    Where where = inside(name);
    const hsize_t size = values.size(), unlimited = H5S_UNLIMITED;
    Dataspace space(H5Screate_simple(1, &size, extent == Extent::extendible ? &unlimited : nullptr), where,
                    "creating dataspace for");
    PropertyList layout(H5Pcreate(H5P_DATASET_CREATE), where, "creating properties for");
    if (extent == Extent::extendible) {
      const hsize_t chunk = 1024;  // 8 KiB of doubles: appends touch one chunk
      check(H5Pset_chunk(layout.get(), 1, &chunk), where, "setting chunks of");
    }
    Dataset dataset(H5Dcreate2(id(), name.c_str(), native_type<T>(), space.get(), H5P_DEFAULT, layout.get(),
                               H5P_DEFAULT), where, "creating dataset");
    if (!values.empty())  // an empty vector may have no buffer, which H5Dwrite refuses
      check(H5Dwrite(dataset.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), where,
            "writing");
  }

  // Refuses any stored type other than T's exactly: a float32 copy of a double
  // would restore a different state without a word.
  template <class T, class Values = std::vector<T>>
  Values read_array(const std::string& name) const {
    Where where = inside(name);
    Dataset dataset(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), where, "opening dataset");
    Datatype type(H5Dget_type(dataset.get()), where, "reading the type of");
    if (check(H5Tequal(type.get(), native_type<T>()), where, "comparing the type of") == 0)
      throw Error(where.file, where.object + " is stored with another number type (size " +
                                  std::to_string(H5Tget_size(type.get())) + " bytes) than this reader expects");
    Dataspace space(H5Dget_space(dataset.get()), where, "reading the shape of");
    if (H5Sget_simple_extent_ndims(space.get()) != 1)
      throw Error(where.file, where.object + " is not one-dimensional");
    hsize_t size = 0;
    check(H5Sget_simple_extent_dims(space.get(), &size, nullptr), where, "reading the size of");
    Values values(size);
    if (size > 0)
      check(H5Dread(dataset.get(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), where,
            "reading");
    return values;
  }

  void write_attribute(const std::string& name, std::int64_t value) const {
    Where where = attribute(name);
    Dataspace space(H5Screate(H5S_SCALAR), where, "creating dataspace for");
    Attribute attr(H5Acreate2(id(), name.c_str(), H5T_NATIVE_INT64, space.get(), H5P_DEFAULT, H5P_DEFAULT), where,
                   "creating");
    check(H5Awrite(attr.get(), H5T_NATIVE_INT64, &value), where, "writing");
  }
  std::int64_t read_int_attribute(const std::string& name) const {
    Where where = attribute(name);
    Attribute attr(H5Aopen(id(), name.c_str(), H5P_DEFAULT), where, "opening");
    std::int64_t value = 0;
    check(H5Aread(attr.get(), H5T_NATIVE_INT64, &value), where, "reading");
    return value;
  }

  void write_real_attribute(const std::string& name, double value) const {
    Where where = attribute(name);
    Dataspace space(H5Screate(H5S_SCALAR), where, "creating dataspace for");
    Attribute attr(H5Acreate2(id(), name.c_str(), H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT, H5P_DEFAULT), where,
                   "creating");
    check(H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, &value), where, "writing");
  }

  void write_string_attribute(const std::string& name, const std::string& text) const {
    Where where = attribute(name);
    Datatype type = string_type(text, where);
    Dataspace space(H5Screate(H5S_SCALAR), where, "creating dataspace for");
    Attribute attr(H5Acreate2(id(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), where,
                   "creating");
    check(H5Awrite(attr.get(), type.get(), text.data()), where, "writing");
  }
  std::string read_string_attribute(const std::string& name) const {
    Where where = attribute(name);
    Attribute attr(H5Aopen(id(), name.c_str(), H5P_DEFAULT), where, "opening");
    Datatype type(H5Aget_type(attr.get()), where, "reading the type of");
    std::string text = string_buffer(type, where);
    check(H5Aread(attr.get(), type.get(), text.data()), where, "reading");
    return trimmed(std::move(text));
  }

  // Long text (JSON documents) goes into a scalar dataset: attributes are
  // limited to 64 KiB.
  void write_string(const std::string& name, const std::string& text) const {
    Where where = inside(name);
    Datatype type = string_type(text, where);
    Dataspace space(H5Screate(H5S_SCALAR), where, "creating dataspace for");
    Dataset dataset(H5Dcreate2(id(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT), where, "creating dataset");
    check(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()), where, "writing");
  }
  std::string read_string(const std::string& name) const {
    Where where = inside(name);
    Dataset dataset(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), where, "opening dataset");
    Datatype type(H5Dget_type(dataset.get()), where, "reading the type of");
    std::string text = string_buffer(type, where);
    check(H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()), where, "reading");
    return trimmed(std::move(text));
  }

 private:
  Node(Group group, Where where) : group_(std::move(group)), where_(std::move(where)) {}
  hid_t id() const { return group_.get(); }
  Where attribute(const std::string& name) const { return {where_.file, "attribute " + inside(name).object}; }

  // Fixed-length UTF-8, which h5py and h5dump show as text. HDF5 has no
  // zero-length string type, so an empty text is stored as one padding byte.
  static Datatype string_type(const std::string& text, const Where& where) {
    Datatype type(H5Tcopy(H5T_C_S1), where, "creating string type for");
    check(H5Tset_size(type.get(), std::max<std::size_t>(text.size(), 1)), where, "sizing string type for");
    check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), where, "padding string type for");
    check(H5Tset_cset(type.get(), H5T_CSET_UTF8), where, "encoding string type for");
    return type;
  }
  // Reading with the stored type itself copies the bytes unconverted.
  static std::string string_buffer(const Datatype& type, const Where& where) {
    if (H5Tget_class(type.get()) != H5T_STRING || check(H5Tis_variable_str(type.get()), where, "inspecting") > 0)
      throw Error(where.file, where.object + " is not a fixed-length string");
    return std::string(H5Tget_size(type.get()), '\0');
  }
  static std::string trimmed(std::string text) {
    text.resize(text.find('\0') == std::string::npos ? text.size() : text.find('\0'));
    return text;
  }

  Group group_;
  Where where_;
};

}  // namespace segsweep::hdf5
