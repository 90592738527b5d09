#pragma once
// A thin RAII layer over the HDF5 C API (Debian's libhdf5-dev), as much of it as the
// checkpoint files need: every handle is closed on scope exit, every failure is an Hdf5Error
// (HDF5's own error stack is not printed), objects are addressed by absolute paths
// ("/simulation/particles/x") and groups are made as needed.
//
// Datasets: 1-D (or N x 3 for vectors of Vec3) arrays of double, int32, int64, uint8, uint32,
// uint64, and strings (one fixed-length string). Attributes: scalars on a group.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace slurry {

class Hdf5Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Owns one hid_t and the function that closes it.
class Hdf5Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Hdf5Handle() = default;
  // Throws Hdf5Error(what) if id < 0 (the HDF5 call that made it failed).
  Hdf5Handle(hid_t id, Closer closer, const std::string& what);
  ~Hdf5Handle() { reset(); }
  Hdf5Handle(Hdf5Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Hdf5Handle& operator=(Hdf5Handle&& o) noexcept;
  Hdf5Handle(const Hdf5Handle&) = delete;
  Hdf5Handle& operator=(const Hdf5Handle&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();   // closes (errors ignored)
  void close();   // closes; throws Hdf5Error if HDF5 reports a failure (e.g. a failed flush)

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

template <class T>
constexpr bool kHdf5Scalar = std::is_same_v<T, double> || std::is_same_v<T, std::int32_t> ||
                             std::is_same_v<T, std::int64_t> || std::is_same_v<T, std::uint8_t> ||
                             std::is_same_v<T, std::uint32_t> || std::is_same_v<T, std::uint64_t>;

class Hdf5File {
 public:
  // A new file (an existing one is truncated). Throws Hdf5Error.
  static Hdf5File create(const std::filesystem::path& path);
  // An existing file, read-only. Throws Hdf5Error when the file is not HDF5 or is damaged
  // (HDF5 refuses, e.g., a file shorter than its superblock says).
  static Hdf5File open_read(const std::filesystem::path& path);
  // True if the file starts with an HDF5 signature.
  static bool is_hdf5(const std::filesystem::path& path);

  // Flushes and closes; throws Hdf5Error if that fails (a checkpoint must not count as written).
  void close() { file_.close(); }

  bool exists(const std::string& path) const;

  template <class T, class A>
  void write(const std::string& path, const std::vector<T, A>& v, hsize_t columns = 1) {
    static_assert(kHdf5Scalar<T>);
    write_raw(path, type_of<T>(), v.data(), v.size(), columns);
  }
  template <class T>
  std::vector<T> read(const std::string& path, hsize_t columns = 1) const {
    static_assert(kHdf5Scalar<T>);
    const std::size_t n = elements(path, columns);
    std::vector<T> v(n);
    read_raw(path, type_of<T>(), v.data(), n);
    return v;
  }
  void write_string(const std::string& path, const std::string& s);
  std::string read_string(const std::string& path) const;

  // Scalar attributes on the group at group_path (made if needed when writing).
  template <class T>
  void set_attribute(const std::string& group_path, const std::string& name, T value) {
    static_assert(kHdf5Scalar<T>);
    write_attribute_raw(group_path, name, type_of<T>(), &value);
  }
  template <class T>
  T attribute(const std::string& group_path, const std::string& name) const {
    static_assert(kHdf5Scalar<T>);
    T value{};
    read_attribute_raw(group_path, name, type_of<T>(), &value);
    return value;
  }
  void set_string_attribute(const std::string& group_path, const std::string& name, const std::string& value);
  std::string string_attribute(const std::string& group_path, const std::string& name) const;
  bool has_attribute(const std::string& group_path, const std::string& name) const;

 private:
  template <class T>
  static hid_t type_of() {
    if constexpr (std::is_same_v<T, double>) return H5T_NATIVE_DOUBLE;
    else if constexpr (std::is_same_v<T, std::int32_t>) return H5T_NATIVE_INT32;
    else if constexpr (std::is_same_v<T, std::int64_t>) return H5T_NATIVE_INT64;
    else if constexpr (std::is_same_v<T, std::uint8_t>) return H5T_NATIVE_UINT8;
    else if constexpr (std::is_same_v<T, std::uint32_t>) return H5T_NATIVE_UINT32;
    else return H5T_NATIVE_UINT64;
  }
  void ensure_group(const std::string& group_path);
  void write_raw(const std::string& path, hid_t type, const void* data, std::size_t n, hsize_t columns);
  std::size_t elements(const std::string& path, hsize_t columns) const;  // checks rank and columns
  void read_raw(const std::string& path, hid_t type, void* data, std::size_t n) const;
  void write_attribute_raw(const std::string& group_path, const std::string& name, hid_t type, const void* v);
  void read_attribute_raw(const std::string& group_path, const std::string& name, hid_t type, void* v) const;

  Hdf5Handle file_;
  std::string name_;  // for messages
};

}  // namespace slurry
