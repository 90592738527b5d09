#pragma once
// ParaView output of the fluid fields: one VTK XML RectilinearGrid (.vtr) per frame with the
// cell data (void fraction, pressure, drag coefficient, cell-centred fluid and solid velocity),
// and a .pvd collection that lists the frames with their times. Every file is written whole
// (write_file_atomically); the .pvd is rewritten after each frame, so it is always readable.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "slurry/fluid/fluid_solver.hpp"
#include "slurry/io/pvd_collection.hpp"

namespace slurry {

// The .vtr text for the solver's current state (owned cells).
std::string fluid_vtr_text(const FluidSolver& solver);
void write_fluid_vtr(const std::filesystem::path& path, const FluidSolver& solver);

class VtkCollection {
 public:
  // pvd_path: e.g. OUT/vtk/fluid.pvd; frames go beside it.
  explicit VtkCollection(std::filesystem::path pvd_path) : pvd_(std::move(pvd_path)) {}
  // Writes the frame `stem_NNNNNN.vtr` next to the .pvd and rewrites the .pvd.
  std::filesystem::path write_frame(const FluidSolver& solver, const std::string& stem = "fluid");
  std::string pvd_text() const;

 private:
  PvdCollection pvd_;
};

}  // namespace slurry
