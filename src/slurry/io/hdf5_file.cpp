#include "slurry/io/hdf5_file.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace slurry {
namespace {

// HDF5 prints its error stack on stderr by default; the messages here say what failed instead.
void silence_hdf5() {
  static const bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

// File access without HDF5's file locks: a checkpoint is written under a temporary name and
// renamed, so locks protect nothing, and they fail on some network file systems (NFS, Lustre).
Hdf5Handle access_properties() {
  Hdf5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot make HDF5 file-access properties");
#if H5_VERSION_GE(1, 10, 7)
  H5Pset_file_locking(fapl.get(), false, true);
#endif
  return fapl;
}

std::string parent_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == 0 || slash == std::string::npos ? "/" : path.substr(0, slash);
}

}  // namespace

Hdf5Handle::Hdf5Handle(hid_t id, Closer closer, const std::string& what) : id_(id), close_(closer) {
  if (id_ < 0) throw Hdf5Error(what);
}

Hdf5Handle& Hdf5Handle::operator=(Hdf5Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
  }
  return *this;
}

void Hdf5Handle::reset() {
  if (id_ >= 0 && close_) close_(id_);
  id_ = -1;
}

void Hdf5Handle::close() {
  if (id_ < 0) return;
  const herr_t st = close_ ? close_(id_) : 0;
  id_ = -1;
  if (st < 0) throw Hdf5Error("closing an HDF5 object failed (disk full?)");
}

Hdf5File Hdf5File::create(const std::filesystem::path& path) {
  silence_hdf5();
  Hdf5File f;
  f.name_ = path.string();
  const Hdf5Handle fapl = access_properties();
  f.file_ = Hdf5Handle(H5Fcreate(f.name_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                       "cannot create " + f.name_);
  return f;
}

bool Hdf5File::is_hdf5(const std::filesystem::path& path) {
  silence_hdf5();
#if H5_VERSION_GE(1, 12, 0)
  const Hdf5Handle fapl = access_properties();
  return H5Fis_accessible(path.string().c_str(), fapl.get()) > 0;
#else
  return H5Fis_hdf5(path.string().c_str()) > 0;
#endif
}

Hdf5File Hdf5File::open_read(const std::filesystem::path& path) {
  silence_hdf5();
  Hdf5File f;
  f.name_ = path.string();
  if (!is_hdf5(path)) throw Hdf5Error(f.name_ + " is not an HDF5 file");
  const Hdf5Handle fapl = access_properties();
  f.file_ = Hdf5Handle(H5Fopen(f.name_.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose,
                       f.name_ + " is damaged (HDF5 cannot open it; truncated?)");
  return f;
}

bool Hdf5File::exists(const std::string& path) const {
  // Every link on the way must exist for H5Lexists to answer about the last one.
  std::size_t pos = 1;
  while (true) {
    const auto next = path.find('/', pos);
    const std::string part = path.substr(0, next);
    if (H5Lexists(file_.get(), part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (next == std::string::npos) return true;
    pos = next + 1;
  }
}

void Hdf5File::ensure_group(const std::string& group_path) {
  if (group_path == "/" || exists(group_path)) return;
  ensure_group(parent_of(group_path));
  Hdf5Handle g(H5Gcreate2(file_.get(), group_path.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
               fmt::format("{}: cannot create group {}", name_, group_path));
}

void Hdf5File::write_raw(const std::string& path, hid_t type, const void* data, std::size_t n, hsize_t columns) {
  ensure_group(parent_of(path));
  const hsize_t rows = columns > 1 ? n / columns : n;
  const hsize_t dims[2] = {rows, columns};
  Hdf5Handle space(H5Screate_simple(columns > 1 ? 2 : 1, dims, nullptr), H5Sclose,
                   fmt::format("{}: cannot make the dataspace of {}", name_, path));
  Hdf5Handle set(H5Dcreate2(file_.get(), path.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose, fmt::format("{}: cannot create dataset {}", name_, path));
  if (n > 0 && H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw Hdf5Error(fmt::format("{}: cannot write dataset {} (disk full?)", name_, path));
  set.close();
}

std::size_t Hdf5File::elements(const std::string& path, hsize_t columns) const {
  if (!exists(path)) throw Hdf5Error(fmt::format("{}: dataset {} is missing", name_, path));
  Hdf5Handle set(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), H5Dclose,
                 fmt::format("{}: cannot open dataset {}", name_, path));
  Hdf5Handle space(H5Dget_space(set.get()), H5Sclose, fmt::format("{}: cannot read the shape of {}", name_, path));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  hsize_t dims[2] = {0, 1};
  if (rank < 1 || rank > 2 || H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0 || (rank == 2) != (columns > 1) ||
      (rank == 2 && dims[1] != columns))
    throw Hdf5Error(fmt::format("{}: dataset {} has the wrong shape", name_, path));
  return static_cast<std::size_t>(dims[0] * (rank == 2 ? dims[1] : 1));
}

void Hdf5File::read_raw(const std::string& path, hid_t type, void* data, std::size_t n) const {
  Hdf5Handle set(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), H5Dclose,
                 fmt::format("{}: cannot open dataset {}", name_, path));
  if (n > 0 && H5Dread(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw Hdf5Error(fmt::format("{}: cannot read dataset {} (damaged?)", name_, path));
}

namespace {

Hdf5Handle string_type(std::size_t length) {
  Hdf5Handle t(H5Tcopy(H5T_C_S1), H5Tclose, "cannot make an HDF5 string type");
  // Fixed length, at least 1 (HDF5 refuses 0); the empty string is stored as one NUL.
  if (H5Tset_size(t.get(), std::max<std::size_t>(1, length)) < 0 || H5Tset_strpad(t.get(), H5T_STR_NULLPAD) < 0)
    throw Hdf5Error("cannot make an HDF5 string type");
  return t;
}

std::string strip_nul(std::string s) {
  const auto end = s.find('\0');
  if (end != std::string::npos) s.resize(end);
  return s;
}

}  // namespace

void Hdf5File::write_string(const std::string& path, const std::string& s) {
  ensure_group(parent_of(path));
  Hdf5Handle type = string_type(s.size());
  Hdf5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "cannot make a scalar dataspace");
  Hdf5Handle set(H5Dcreate2(file_.get(), path.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose, fmt::format("{}: cannot create dataset {}", name_, path));
  const std::string padded = s.empty() ? std::string(1, '\0') : s;
  if (H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, padded.data()) < 0)
    throw Hdf5Error(fmt::format("{}: cannot write dataset {} (disk full?)", name_, path));
  set.close();
}

std::string Hdf5File::read_string(const std::string& path) const {
  if (!exists(path)) throw Hdf5Error(fmt::format("{}: dataset {} is missing", name_, path));
  Hdf5Handle set(H5Dopen2(file_.get(), path.c_str(), H5P_DEFAULT), H5Dclose,
                 fmt::format("{}: cannot open dataset {}", name_, path));
  Hdf5Handle type(H5Dget_type(set.get()), H5Tclose, fmt::format("{}: cannot read the type of {}", name_, path));
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0)
    throw Hdf5Error(fmt::format("{}: dataset {} is not a fixed-length string", name_, path));
  const std::size_t n = H5Tget_size(type.get());
  std::string s(n, '\0');
  Hdf5Handle mem = string_type(n);
  if (H5Dread(set.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data()) < 0)
    throw Hdf5Error(fmt::format("{}: cannot read dataset {} (damaged?)", name_, path));
  return strip_nul(std::move(s));
}

bool Hdf5File::has_attribute(const std::string& group_path, const std::string& name) const {
  return (group_path == "/" || exists(group_path)) && H5Aexists_by_name(file_.get(), group_path.c_str(), name.c_str(), H5P_DEFAULT) > 0;
}

void Hdf5File::write_attribute_raw(const std::string& group_path, const std::string& name, hid_t type, const void* v) {
  ensure_group(group_path);
  Hdf5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "cannot make a scalar dataspace");
  Hdf5Handle a(H5Acreate_by_name(file_.get(), group_path.c_str(), name.c_str(), type, space.get(), H5P_DEFAULT,
                                 H5P_DEFAULT, H5P_DEFAULT),
               H5Aclose, fmt::format("{}: cannot create attribute {} of {}", name_, name, group_path));
  if (H5Awrite(a.get(), type, v) < 0)
    throw Hdf5Error(fmt::format("{}: cannot write attribute {} of {}", name_, name, group_path));
}

void Hdf5File::read_attribute_raw(const std::string& group_path, const std::string& name, hid_t type, void* v) const {
  if (!has_attribute(group_path, name))
    throw Hdf5Error(fmt::format("{}: attribute {} of {} is missing", name_, name, group_path));
  Hdf5Handle a(H5Aopen_by_name(file_.get(), group_path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
               fmt::format("{}: cannot open attribute {} of {}", name_, name, group_path));
  Hdf5Handle space(H5Aget_space(a.get()), H5Sclose, "cannot read an attribute's shape");
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    throw Hdf5Error(fmt::format("{}: attribute {} of {} is not a scalar", name_, name, group_path));
  if (H5Aread(a.get(), type, v) < 0)
    throw Hdf5Error(fmt::format("{}: cannot read attribute {} of {}", name_, name, group_path));
}

void Hdf5File::set_string_attribute(const std::string& group_path, const std::string& name, const std::string& value) {
  ensure_group(group_path);
  Hdf5Handle type = string_type(value.size());
  Hdf5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "cannot make a scalar dataspace");
  Hdf5Handle a(H5Acreate_by_name(file_.get(), group_path.c_str(), name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                                 H5P_DEFAULT, H5P_DEFAULT),
               H5Aclose, fmt::format("{}: cannot create attribute {} of {}", name_, name, group_path));
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  if (H5Awrite(a.get(), type.get(), padded.data()) < 0)
    throw Hdf5Error(fmt::format("{}: cannot write attribute {} of {}", name_, name, group_path));
}

std::string Hdf5File::string_attribute(const std::string& group_path, const std::string& name) const {
  if (!has_attribute(group_path, name))
    throw Hdf5Error(fmt::format("{}: attribute {} of {} is missing", name_, name, group_path));
  Hdf5Handle a(H5Aopen_by_name(file_.get(), group_path.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
               fmt::format("{}: cannot open attribute {} of {}", name_, name, group_path));
  Hdf5Handle type(H5Aget_type(a.get()), H5Tclose, "cannot read an attribute's type");
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0)
    throw Hdf5Error(fmt::format("{}: attribute {} of {} is not a fixed-length string", name_, name, group_path));
  const std::size_t n = H5Tget_size(type.get());
  std::string s(n, '\0');
  Hdf5Handle mem = string_type(n);
  if (H5Aread(a.get(), mem.get(), s.data()) < 0)
    throw Hdf5Error(fmt::format("{}: cannot read attribute {} of {}", name_, name, group_path));
  return strip_nul(std::move(s));
}

}  // namespace slurry
