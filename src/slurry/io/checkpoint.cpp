#include "slurry/io/checkpoint.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <system_error>

#include "slurry/core/error.hpp"

namespace slurry {
namespace {

// fsync of a file or a folder; throws std::system_error.
void sync_path(const std::filesystem::path& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "cannot open " + p.string() + " to sync it");
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw std::system_error(err, std::generic_category(), "cannot sync " + p.string());
}

}  // namespace

void write_checkpoint_file(const std::filesystem::path& path, const std::function<void(CheckpointWriter&)>& fill) {
  namespace fs = std::filesystem;
  const fs::path tmp = path.string() + ".tmp";
  try {
    {
      Hdf5File f = Hdf5File::create(tmp);
      f.set_string_attribute("/", "format", kCheckpointFormat);
      f.set_attribute<std::int64_t>("/", "version", kCheckpointVersion);
      CheckpointWriter w(f);
      fill(w);
      f.close();
    }
    sync_path(tmp, false);
    fs::rename(tmp, path);
    sync_path(path.has_parent_path() ? path.parent_path() : fs::path("."), true);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

Hdf5File open_checkpoint_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError("--restart", name, "no checkpoint there; run without --restart to start the run");
  try {
    Hdf5File f = Hdf5File::open_read(path);
    const std::string format = f.has_attribute("/", "format") ? f.string_attribute("/", "format") : "";
    if (format != kCheckpointFormat)
      throw InputError("--restart", name, fmt::format("not a slurry checkpoint (format attribute \"{}\", expected \"{}\")",
                                                      format, kCheckpointFormat));
    const auto version = f.attribute<std::int64_t>("/", "version");
    if (version != kCheckpointVersion)
      throw InputError("--restart", name, fmt::format("checkpoint format version {}, this slurry reads version {}; "
                                                      "restart it with the slurry that wrote it",
                                                      version, kCheckpointVersion));
    return f;
  } catch (const Hdf5Error& e) {
    throw InputError("--restart", name, std::string("cannot read the checkpoint: ") + e.what());
  }
}

}  // namespace slurry
