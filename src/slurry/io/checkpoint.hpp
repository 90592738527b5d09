#pragma once
// Checkpoint files (docs/checkpoint.md): HDF5, written whole or not at all, read back with
// every problem reported as a clear InputError.
//
// CheckpointWriter and CheckpointReader have the same visiting interface, so that one
// template lists what a piece of state holds, in one place, for both directions:
//
//   template <class Ar> void io(Ar& ar, Thing& t) {
//     ar.value("time", t.time);          // a scalar: an attribute of the current group
//     ar.array("x", t.x);                // a std::vector: a dataset in the current group
//     ar.group("fluid", [&] { ... });    // a sub-group
//   }
//
// Scalars: double, int, long, std::size_t, std::uint64_t, bool, std::string (strings are
// datasets, so that they may be long). Arrays: std::vector of double, int, long, std::uint8_t,
// std::uint32_t, std::uint64_t, and Vec3 (an N x 3 dataset). The reader replaces the
// contents of the vectors it reads.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "slurry/core/vec3.hpp"
#include "slurry/io/hdf5_file.hpp"

namespace slurry {

inline constexpr const char* kCheckpointFormat = "slurry checkpoint";
inline constexpr std::int64_t kCheckpointVersion = 1;

namespace detail {
template <class T>
using Hdf5Stored = std::conditional_t<std::is_same_v<T, bool>, std::uint8_t,
                  std::conditional_t<std::is_same_v<T, int>, std::int32_t,
                  std::conditional_t<std::is_same_v<T, long>, std::int64_t,
                  std::conditional_t<std::is_same_v<T, unsigned long>, std::uint64_t, T>>>>;
}  // namespace detail

class CheckpointArchive {
 public:
  // Calls f() with the current group set to the sub-group `name`.
  template <class F>
  void group(const std::string& name, F&& f) {
    const std::string saved = group_;
    group_ = path(name);
    f();
    group_ = saved;
  }
  const std::string& current_group() const { return group_; }

 protected:
  std::string path(const std::string& name) const { return (group_ == "/" ? "/" : group_ + "/") + name; }
  std::string group_ = "/";
};

class CheckpointWriter : public CheckpointArchive {
 public:
  static constexpr bool writing = true;
  explicit CheckpointWriter(Hdf5File& file) : file_(file) {}

  template <class T>
  void value(const std::string& name, const T& v) {
    if constexpr (std::is_same_v<T, std::string>) file_.write_string(path(name), v);
    else file_.set_attribute<detail::Hdf5Stored<T>>(group_, name, static_cast<detail::Hdf5Stored<T>>(v));
  }
  template <class T, class A>
  void array(const std::string& name, const std::vector<T, A>& v) {
    if constexpr (std::is_same_v<T, Vec3>) {
      std::vector<double> flat(3 * v.size());
      for (std::size_t i = 0; i < v.size(); ++i) {
        flat[3 * i] = v[i].x;
        flat[3 * i + 1] = v[i].y;
        flat[3 * i + 2] = v[i].z;
      }
      file_.write(path(name), flat, 3);
    } else if constexpr (std::is_same_v<detail::Hdf5Stored<T>, T>) {
      file_.write(path(name), v);
    } else {
      file_.write(path(name), std::vector<detail::Hdf5Stored<T>>(v.begin(), v.end()));
    }
  }
  Hdf5File& file() { return file_; }

 private:
  Hdf5File& file_;
};

class CheckpointReader : public CheckpointArchive {
 public:
  static constexpr bool writing = false;
  explicit CheckpointReader(const Hdf5File& file) : file_(file) {}

  template <class T>
  void value(const std::string& name, T& v) const {
    if constexpr (std::is_same_v<T, std::string>) v = file_.read_string(path(name));
    else v = static_cast<T>(file_.attribute<detail::Hdf5Stored<T>>(group_, name));
  }
  template <class T, class A>
  void array(const std::string& name, std::vector<T, A>& v) const {
    if constexpr (std::is_same_v<T, Vec3>) {
      const std::vector<double> flat = file_.read<double>(path(name), 3);
      v.resize(flat.size() / 3);
      for (std::size_t i = 0; i < v.size(); ++i) v[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
    } else if constexpr (std::is_same_v<detail::Hdf5Stored<T>, T> && std::is_same_v<A, std::allocator<T>>) {
      v = file_.read<T>(path(name));
    } else {
      const auto stored = file_.read<detail::Hdf5Stored<T>>(path(name));
      v.assign(stored.begin(), stored.end());
    }
  }
  bool has(const std::string& name) const { return file_.exists(path(name)); }
  const Hdf5File& file() const { return file_; }

 private:
  const Hdf5File& file_;
};

// Writes a checkpoint at `path` atomically: `fill` writes the contents into path + ".tmp",
// which is closed, fsync'ed and renamed over `path` (and the folder fsync'ed). If anything
// fails (fill throws, the disk is full) the temporary file is removed, an existing checkpoint
// at `path` is left as it was, and the error is rethrown.
void write_checkpoint_file(const std::filesystem::path& path, const std::function<void(CheckpointWriter&)>& fill);

// Opens a checkpoint for reading and checks that it is one of ours, of this format version.
// Throws InputError naming the file and what is wrong: missing, not HDF5, damaged (e.g.
// truncated), another format, another version.
Hdf5File open_checkpoint_file(const std::filesystem::path& path);

}  // namespace slurry
