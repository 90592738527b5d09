#pragma once
// Time averages over the averaging window with a standard error from block averages: the
// samples are split into contiguous blocks (default 10), so correlated neighbours in time do
// not make the error look smaller than it is.
#include <cmath>
#include <vector>

namespace slurry {

struct MeanWithError {
  double mean = 0;
  double error = 0;   // standard error of the mean
  bool has_error = false;  // false with fewer than 2 blocks
};

inline MeanWithError block_average(const std::vector<double>& x, int blocks = 10) {
  MeanWithError r;
  const std::size_t n = x.size();
  if (n == 0) return r;
  double s = 0;
  for (double v : x) s += v;
  r.mean = s / static_cast<double>(n);
  const std::size_t nb = std::min<std::size_t>(static_cast<std::size_t>(blocks), n / 2);
  if (nb < 2) return r;
  const std::size_t per = n / nb;
  std::vector<double> means(nb, 0.0);
  for (std::size_t b = 0; b < nb; ++b) {
    for (std::size_t i = b * per; i < (b + 1) * per; ++i) means[b] += x[i];
    means[b] /= static_cast<double>(per);
  }
  double m = 0;
  for (double v : means) m += v;
  m /= static_cast<double>(nb);
  double var = 0;
  for (double v : means) var += (v - m) * (v - m);
  var /= static_cast<double>(nb - 1);
  r.error = std::sqrt(var / static_cast<double>(nb));
  r.has_error = true;
  return r;
}

}  // namespace slurry
