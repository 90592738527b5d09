#include "slurry/io/pvd_collection.hpp"

#include <fmt/format.h>

#include "slurry/io/atomic_file.hpp"

namespace slurry {

void PvdCollection::add_frame(double time, const std::string& file) {
  frames_.emplace_back(time, file);
  write_file_atomically(pvd_, text());
}

std::string PvdCollection::text() const {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
                  "  <Collection>\n";
  for (const auto& [t, file] : frames_)
    s += fmt::format("    <DataSet timestep=\"{:.10g}\" group=\"\" part=\"0\" file=\"{}\"/>\n", t, file);
  s += "  </Collection>\n</VTKFile>\n";
  return s;
}

}  // namespace slurry
