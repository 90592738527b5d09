#pragma once
// ParaView output of the particles: one VTK XML UnstructuredGrid (.vtu, ASCII) per frame with
// one vertex per particle and its radius, species, id, velocity, angular velocity, force and
// contact count; the box size and (Lees-Edwards) offset go into the field data.
#include <filesystem>
#include <string>
#include <vector>

#include "slurry/domain/box.hpp"
#include "slurry/particles/particle_set.hpp"

namespace slurry {

std::string particles_vtu_text(const ParticleSet& p, const Box& box, double time,
                               const std::vector<int>& contacts_per_particle);
void write_particles_vtu(const std::filesystem::path& path, const ParticleSet& p, const Box& box, double time,
                         const std::vector<int>& contacts_per_particle);

}  // namespace slurry
