#include "slurry/neighbors/particle_halo.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "slurry/core/error.hpp"

namespace slurry {
namespace {

// A whole particle on the wire: the 24 double arrays, species, id.
constexpr std::size_t kParticleDoubles = 26;
// A ghost's per-step update: position, velocity, angular velocity.
constexpr std::size_t kGhostDoubles = 9;
constexpr std::size_t kHistoryDoubles = 5;  // lo id, hi id, spring

void pack_particle(ParticleSet& p, std::size_t i, std::vector<double>& out) {
  for (auto* v : p.double_arrays()) out.push_back((*v)[i]);
  out.push_back(static_cast<double>(p.species[i]));
  out.push_back(static_cast<double>(p.id[i]));
}

// Appends one particle read from `in` at `at`; returns the position after it.
std::size_t unpack_particle(ParticleSet& p, std::span<const double> in, std::size_t at) {
  const std::size_t i = p.size();
  p.resize(i + 1);
  for (auto* v : p.double_arrays()) (*v)[i] = in[at++];
  p.species[i] = static_cast<int>(in[at++]);
  p.id[i] = static_cast<std::int64_t>(in[at++]);
  return at;
}

}  // namespace

ParticleHalo::ParticleHalo(const Comm& comm, const Decomposition& decomposition, double reach)
    : comm_(comm), d_(decomposition), reach_(reach) {
  partners_ = d_.partners(comm_.rank(), reach_);
  for (std::size_t k = 0; k < partners_.size(); ++k) partner_slot_[partners_[k]] = k;
  send_index_.assign(partners_.size(), {});
  recv_count_.assign(partners_.size(), 0);
  send_.assign(partners_.size(), {});
}

std::size_t ParticleHalo::ghosts_sent() const {
  std::size_t s = 0;
  for (const auto& v : send_index_) s += v.size();
  return s;
}

void ParticleHalo::migrate(ParticleSet& p, std::vector<PairHistory>& histories, ParticleRider* rider) {
  const std::size_t n = p.size(), np = partners_.size();
  const int me = comm_.rank();
  // Where each particle goes (or stays: -1).
  std::vector<int> dest(n, -1);
  std::unordered_map<std::int64_t, std::size_t> leaving;  // id -> partner slot
  std::vector<std::vector<std::int64_t>> ids(np);
  for (std::size_t i = 0; i < n; ++i) {
    const int r = d_.owner(p.position(i));
    if (r == me) continue;
    const auto it = partner_slot_.find(r);
    if (it == partner_slot_.end())
      throw RuntimeFailure(fmt::format("particle {} at ({:.6g}, {:.6g}, {:.6g}) m landed in the brick of rank {}, which is "
                                       "not a neighbour of rank {}: it moved farther than the interaction reach between "
                                       "two neighbour rebuilds",
                                       p.id[i], p.x[i], p.y[i], p.z[i], r, me));
    dest[i] = static_cast<int>(it->second);
    ++migrated_;
    leaving[p.id[i]] = it->second;
    ids[it->second].push_back(p.id[i]);
  }
  // Message to each partner: [particles, histories, rider doubles] counts, then the three parts.
  std::vector<std::vector<double>> parts_p(np), parts_h(np), parts_r(np);
  for (std::size_t i = 0; i < n; ++i)
    if (dest[i] >= 0) pack_particle(p, i, parts_p[dest[i]]);
  for (const PairHistory& h : histories) {
    const auto a = leaving.find(h.lo), b = leaving.find(h.hi);
    const double row[kHistoryDoubles] = {static_cast<double>(h.lo), static_cast<double>(h.hi), h.sx, h.sy, h.sz};
    if (a != leaving.end()) parts_h[a->second].insert(parts_h[a->second].end(), row, row + kHistoryDoubles);
    if (b != leaving.end() && (a == leaving.end() || b->second != a->second))
      parts_h[b->second].insert(parts_h[b->second].end(), row, row + kHistoryDoubles);
  }
  if (rider)
    for (std::size_t k = 0; k < np; ++k) rider->pack_and_drop(ids[k], parts_r[k]);
  for (std::size_t k = 0; k < np; ++k) {
    std::vector<double>& m = send_[k];
    m.clear();
    m.push_back(static_cast<double>(parts_p[k].size() / kParticleDoubles));
    m.push_back(static_cast<double>(parts_h[k].size() / kHistoryDoubles));
    m.push_back(static_cast<double>(parts_r[k].size()));
    m.insert(m.end(), parts_p[k].begin(), parts_p[k].end());
    m.insert(m.end(), parts_h[k].begin(), parts_h[k].end());
    m.insert(m.end(), parts_r[k].begin(), parts_r[k].end());
  }
  comm_.exchange(partners_, send_, recv_, false);

  // The emigrants leave (the others keep their order), the immigrants are appended.
  std::size_t w = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (dest[i] >= 0) continue;
    if (w != i) {
      for (auto* v : p.double_arrays()) (*v)[w] = (*v)[i];
      p.species[w] = p.species[i];
      p.id[w] = p.id[i];
    }
    ++w;
  }
  p.resize(w);
  for (std::size_t k = 0; k < np; ++k) {
    const std::span<const double> m(recv_[k]);
    if (m.size() < 3) throw RuntimeFailure("particle migration: a short message");
    const auto count = static_cast<std::size_t>(m[0]), hist = static_cast<std::size_t>(m[1]),
               rows = static_cast<std::size_t>(m[2]);
    std::size_t at = 3;
    for (std::size_t q = 0; q < count; ++q) at = unpack_particle(p, m, at);
    for (std::size_t q = 0; q < hist; ++q, at += kHistoryDoubles)
      histories.push_back({static_cast<std::int64_t>(m[at]), static_cast<std::int64_t>(m[at + 1]), m[at + 2], m[at + 3], m[at + 4]});
    if (rider && rows > 0) rider->unpack(m.subspan(at, rows));
  }
}

void ParticleHalo::make_ghosts(ParticleSet& p) {
  const std::size_t n = p.owned(), np = partners_.size();
  const double r2 = reach_ * reach_;
  for (std::size_t k = 0; k < np; ++k) {
    send_index_[k].clear();
    send_[k].clear();
    for (std::size_t i = 0; i < n; ++i)
      if (d_.distance2(p.position(i), partners_[k]) < r2) {
        send_index_[k].push_back(static_cast<std::uint32_t>(i));
        pack_particle(p, i, send_[k]);
      }
  }
  comm_.exchange(partners_, send_, recv_, false);
  for (std::size_t k = 0; k < np; ++k) {
    recv_count_[k] = recv_[k].size() / kParticleDoubles;
    const std::span<const double> m(recv_[k]);
    for (std::size_t at = 0; at < m.size();) at = unpack_particle(p, m, at);
  }
  p.ghosts = p.size() - n;
}

void ParticleHalo::update_ghosts(ParticleSet& p) {
  const std::size_t np = partners_.size();
  for (std::size_t k = 0; k < np; ++k) {
    std::vector<double>& m = send_[k];
    m.resize(kGhostDoubles * send_index_[k].size());
    double* o = m.data();
    for (const std::uint32_t i : send_index_[k]) {
      *o++ = p.x[i];
      *o++ = p.y[i];
      *o++ = p.z[i];
      *o++ = p.vx[i];
      *o++ = p.vy[i];
      *o++ = p.vz[i];
      *o++ = p.wx[i];
      *o++ = p.wy[i];
      *o++ = p.wz[i];
    }
    recv_[k].resize(kGhostDoubles * recv_count_[k]);
  }
  comm_.exchange(partners_, send_, recv_, true);
  std::size_t g = p.owned();
  for (std::size_t k = 0; k < np; ++k) {
    const double* in = recv_[k].data();
    for (std::size_t q = 0; q < recv_count_[k]; ++q, ++g) {
      p.x[g] = *in++;
      p.y[g] = *in++;
      p.z[g] = *in++;
      p.vx[g] = *in++;
      p.vy[g] = *in++;
      p.vz[g] = *in++;
      p.wx[g] = *in++;
      p.wy[g] = *in++;
      p.wz[g] = *in++;
    }
  }
}

}  // namespace slurry
