#include "slurry/interactions/force_buffers.hpp"

#include <algorithm>

namespace slurry {

void ForceBuffers::build(int t_count, const std::vector<std::uint32_t>& first, const std::vector<std::uint32_t>& partner) {
  team = t_count;
  rows = first.empty() ? 0 : first.size() - 1;
  pairs = partner.size();
  // Block t starts at the first row whose pairs begin at or after t/team of all pairs.
  row_begin.assign(static_cast<std::size_t>(team) + 1, rows);
  row_begin[0] = 0;
  for (int t = 1; t < team; ++t) {
    const std::uint32_t target = static_cast<std::uint32_t>(pairs * static_cast<std::size_t>(t) / team);
    const auto it = std::lower_bound(first.begin(), first.begin() + static_cast<std::ptrdiff_t>(rows), target);
    row_begin[t] = std::max(row_begin[t - 1], static_cast<std::size_t>(it - first.begin()));
  }
  slot.assign(pairs, -1);
  foreign.resize(static_cast<std::size_t>(team));
  f.resize(static_cast<std::size_t>(team));
  for (int t = 0; t < team; ++t) {
    const std::size_t lo = row_begin[t], hi = row_begin[t + 1];
    std::vector<std::uint32_t>& out = foreign[t];
    out.clear();
    for (std::size_t i = lo; i < hi; ++i)
      for (std::uint32_t q = first[i]; q < first[i + 1]; ++q)
        if (partner[q] < lo || partner[q] >= hi) out.push_back(partner[q]);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    for (std::size_t i = lo; i < hi; ++i)
      for (std::uint32_t q = first[i]; q < first[i + 1]; ++q)
        if (partner[q] < lo || partner[q] >= hi)
          slot[q] = static_cast<std::int32_t>(std::lower_bound(out.begin(), out.end(), partner[q]) - out.begin());
    f[t].assign(6 * out.size(), 0.0);
  }
}

}  // namespace slurry
