#include "slurry/io/vtk_particles.hpp"

#include <fmt/format.h>

#include "slurry/io/atomic_file.hpp"

namespace slurry {
namespace {

template <class F>
void array(std::string& s, const char* type, const char* name, int components, std::size_t n, F value) {
  s += fmt::format("        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">\n", type, name,
                   components);
  for (std::size_t i = 0; i < n; ++i) s += "          " + value(i) + "\n";
  s += "        </DataArray>\n";
}

}  // namespace

std::string particles_vtu_text(const ParticleSet& p, const Box& box, double time, const std::vector<int>& contacts) {
  const std::size_t n = p.size();
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
                  "  <UnstructuredGrid>\n    <FieldData>\n";
  s += fmt::format("      <DataArray type=\"Float64\" Name=\"TIME\" NumberOfTuples=\"1\" format=\"ascii\">{:.10g}</DataArray>\n", time);
  s += fmt::format("      <DataArray type=\"Float64\" Name=\"box_size\" NumberOfComponents=\"3\" NumberOfTuples=\"1\" "
                   "format=\"ascii\">{:.10g} {:.10g} {:.10g}</DataArray>\n",
                   box.L.x, box.L.y, box.L.z);
  s += fmt::format("      <DataArray type=\"Float64\" Name=\"lees_edwards_offset\" NumberOfTuples=\"1\" "
                   "format=\"ascii\">{:.10g}</DataArray>\n    </FieldData>\n",
                   box.lees_edwards ? box.le_offset : 0.0);
  s += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n      <Points>\n", n, n);
  array(s, "Float64", "position", 3, n, [&](std::size_t i) { return fmt::format("{:.10g} {:.10g} {:.10g}", p.x[i], p.y[i], p.z[i]); });
  s += "      </Points>\n      <PointData Scalars=\"radius\">\n";
  array(s, "Float64", "radius", 1, n, [&](std::size_t i) { return fmt::format("{:.10g}", p.radius[i]); });
  array(s, "Int32", "species", 1, n, [&](std::size_t i) { return fmt::format("{}", p.species[i]); });
  array(s, "Int64", "id", 1, n, [&](std::size_t i) { return fmt::format("{}", p.id[i]); });
  array(s, "Float64", "velocity", 3, n, [&](std::size_t i) { return fmt::format("{:.8g} {:.8g} {:.8g}", p.vx[i], p.vy[i], p.vz[i]); });
  array(s, "Float64", "angular_velocity", 3, n, [&](std::size_t i) { return fmt::format("{:.8g} {:.8g} {:.8g}", p.wx[i], p.wy[i], p.wz[i]); });
  array(s, "Float64", "force", 3, n, [&](std::size_t i) { return fmt::format("{:.8g} {:.8g} {:.8g}", p.fx[i], p.fy[i], p.fz[i]); });
  array(s, "Int32", "contacts", 1, n, [&](std::size_t i) { return fmt::format("{}", i < contacts.size() ? contacts[i] : 0); });
  s += "      </PointData>\n      <Cells>\n";
  array(s, "Int64", "connectivity", 1, n, [](std::size_t i) { return fmt::format("{}", i); });
  array(s, "Int64", "offsets", 1, n, [](std::size_t i) { return fmt::format("{}", i + 1); });
  array(s, "UInt8", "types", 1, n, [](std::size_t) { return std::string("1"); });  // VTK_VERTEX
  s += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return s;
}

void write_particles_vtu(const std::filesystem::path& path, const ParticleSet& p, const Box& box, double time,
                         const std::vector<int>& contacts) {
  write_file_atomically(path, particles_vtu_text(p, box, time, contacts));
}

}  // namespace slurry
