#pragma once
// A ParaView .pvd time collection: the list of frames (time, file relative to the .pvd),
// rewritten whole after every frame so that it is always readable.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace slurry {

class PvdCollection {
 public:
  explicit PvdCollection(std::filesystem::path pvd_path) : pvd_(std::move(pvd_path)) {}
  // Registers `file` (a name beside the .pvd) at `time` and rewrites the .pvd.
  void add_frame(double time, const std::string& file);
  std::size_t frames() const { return frames_.size(); }
  std::filesystem::path directory() const { return pvd_.parent_path(); }
  std::string text() const;

 private:
  std::filesystem::path pvd_;
  std::vector<std::pair<double, std::string>> frames_;
};

}  // namespace slurry
