#include "slurry/fluid/fluid_vtk.hpp"

#include <fmt/core.h>

#include "slurry/io/atomic_file.hpp"

namespace slurry {

namespace {

void append_cell_scalar(std::string& s, const char* name, const FluidGrid& g, const std::vector<double>& f) {
  s += fmt::format("        <DataArray type=\"Float64\" Name=\"{}\" format=\"ascii\">\n", name);
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j) {
      s += "         ";
      for (int i = 0; i < g.nx(); ++i) s += fmt::format(" {:.10g}", f[g.index(i, j, k)]);
      s += "\n";
    }
  s += "        </DataArray>\n";
}

template <class Get>
void append_cell_vector(std::string& s, const char* name, const FluidGrid& g, Get&& get) {
  s += fmt::format("        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"3\" format=\"ascii\">\n", name);
  for (int k = 0; k < g.nz(); ++k)
    for (int j = 0; j < g.ny(); ++j) {
      s += "         ";
      for (int i = 0; i < g.nx(); ++i) {
        const Vec3 v = get(i, j, k);
        s += fmt::format(" {:.10g} {:.10g} {:.10g}", v.x, v.y, v.z);
      }
      s += "\n";
    }
  s += "        </DataArray>\n";
}

}  // namespace

std::string fluid_vtr_text(const FluidSolver& solver) {
  const FluidGrid& g = solver.grid();
  const FluidFields& f = solver.fields();
  const std::string extent = fmt::format("0 {} 0 {} 0 {}", g.nx(), g.ny(), g.nz());
  std::string s;
  s += "<?xml version=\"1.0\"?>\n";
  s += "<VTKFile type=\"RectilinearGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n";
  s += fmt::format("  <RectilinearGrid WholeExtent=\"{}\">\n", extent);
  s += fmt::format("    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
                   "format=\"ascii\">{:.10g}</DataArray>\n    </FieldData>\n", solver.time());
  s += fmt::format("    <Piece Extent=\"{}\">\n", extent);
  s += "      <CellData Scalars=\"void_fraction\" Vectors=\"fluid_velocity\">\n";
  append_cell_scalar(s, "void_fraction", g, f.void_fraction);
  append_cell_scalar(s, "pressure", g, f.pressure);
  append_cell_scalar(s, "drag_coefficient", g, f.drag_coefficient);
  append_cell_vector(s, "fluid_velocity", g, [&](int i, int j, int k) { return solver.cell_velocity(i, j, k); });
  append_cell_vector(s, "solid_velocity", g, [&](int i, int j, int k) {
    const std::size_t P = g.index(i, j, k);
    return Vec3{f.solid_velocity[0][P], f.solid_velocity[1][P], f.solid_velocity[2][P]};
  });
  s += "      </CellData>\n      <Coordinates>\n";
  for (int d = 0; d < 3; ++d) {
    s += fmt::format("        <DataArray type=\"Float64\" Name=\"{}\" format=\"ascii\">\n         ", "xyz"[d]);
    for (int i = 0; i <= g.n(d); ++i) s += fmt::format(" {:.10g}", g.face_position(d, i));
    s += "\n        </DataArray>\n";
  }
  s += "      </Coordinates>\n    </Piece>\n  </RectilinearGrid>\n</VTKFile>\n";
  return s;
}

void write_fluid_vtr(const std::filesystem::path& path, const FluidSolver& solver) {
  write_file_atomically(path, fluid_vtr_text(solver));
}

std::filesystem::path VtkCollection::write_frame(const FluidSolver& solver, const std::string& stem) {
  const std::string name = fmt::format("{}_{:06d}.vtr", stem, pvd_.frames());
  const std::filesystem::path path = pvd_.directory() / name;
  write_fluid_vtr(path, solver);
  pvd_.add_frame(solver.time(), name);
  return path;
}

std::string VtkCollection::pvd_text() const { return pvd_.text(); }

}  // namespace slurry
