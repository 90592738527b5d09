#include "slurry/core/cpu_budget.hpp"

#include <omp.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include <fmt/format.h>

namespace slurry {

namespace {

std::optional<long> parse_long(std::string_view s) {
  long v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || end != s.data() + s.size()) return std::nullopt;
  return v;
}

std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// The cgroup path of this process for a v2 hierarchy ("0::PATH") or the v1 hierarchy holding the
// `cpu` controller ("N:cpu,cpuacct:PATH"), from /proc/self/cgroup; "" when none.
std::string own_cgroup(bool v2) {
  std::ifstream in("/proc/self/cgroup");
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t a = line.find(':'), b = a == std::string::npos ? a : line.find(':', a + 1);
    if (b == std::string::npos) continue;
    const std::string controllers = line.substr(a + 1, b - a - 1), path = line.substr(b + 1);
    if (v2 && line.compare(0, a, "0") == 0 && controllers.empty()) return path;
    if (!v2) {
      std::stringstream list(controllers);
      std::string c;
      while (std::getline(list, c, ','))
        if (c == "cpu") return path;
    }
  }
  return "";
}

// The folders from the cgroup's own up to the hierarchy's root: a quota on any of them applies.
std::vector<std::string> up_to_root(const std::string& root, std::string path) {
  std::vector<std::string> out;
  while (!path.empty() && path != "/") {
    out.push_back(root + path);
    path.erase(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/'));
  }
  out.push_back(root);
  return out;
}

std::optional<int> tighter(std::optional<int> a, std::optional<int> b) {
  if (!a) return b;
  if (!b) return a;
  return std::min(*a, *b);
}

std::optional<int> cgroup_quota_cpus() {
  std::optional<int> cpus;
  if (std::ifstream("/sys/fs/cgroup/cgroup.controllers").good()) {  // v2 (unified)
    for (const std::string& dir : up_to_root("/sys/fs/cgroup", own_cgroup(true)))
      cpus = tighter(cpus, cpus_of_cgroup_v2(first_line(dir + "/cpu.max")));
    return cpus;
  }
  for (const char* mount : {"/sys/fs/cgroup/cpu", "/sys/fs/cgroup/cpu,cpuacct"}) {
    if (!std::ifstream(std::string(mount) + "/cpu.cfs_period_us").good()) continue;
    for (const std::string& dir : up_to_root(mount, own_cgroup(false))) {
      const std::optional<long> q = parse_long(first_line(dir + "/cpu.cfs_quota_us"));
      const std::optional<long> p = parse_long(first_line(dir + "/cpu.cfs_period_us"));
      if (q && p) cpus = tighter(cpus, cpus_of_cgroup_v1(*q, *p));
    }
    return cpus;
  }
  return std::nullopt;
}

}  // namespace

std::optional<int> cpus_of_cgroup_v1(long quota_us, long period_us) {
  if (quota_us <= 0 || period_us <= 0) return std::nullopt;  // -1: no quota
  const double cpus = std::ceil(static_cast<double>(quota_us) / static_cast<double>(period_us));
  return static_cast<int>(std::clamp(cpus, 1.0, 1e6));  // a quota of a million CPUs is none
}

std::optional<int> cpus_of_cgroup_v2(std::string_view cpu_max) {
  const std::size_t space = cpu_max.find(' ');
  if (space == std::string_view::npos) return std::nullopt;
  const std::string_view quota = cpu_max.substr(0, space);
  if (quota == "max") return std::nullopt;
  const std::optional<long> q = parse_long(quota), p = parse_long(cpu_max.substr(space + 1));
  if (!q || !p) return std::nullopt;
  return cpus_of_cgroup_v1(*q, *p);
}

int usable_cpus() {
  static const int cpus = [] {
    const int procs = std::max(1, omp_get_num_procs());
    const std::optional<int> quota = cgroup_quota_cpus();
    return quota ? std::min(procs, *quota) : procs;
  }();
  return cpus;
}

std::string oversubscription_warning(int threads, int cpus) {
  if (threads <= cpus) return "";
  return fmt::format(
      "{} threads (--threads or OMP_NUM_THREADS) but this process can use {} CPU(s) (its affinity mask and "
      "CPU quota): a thread waiting at a barrier for one that is not running costs the step several times "
      "over (docs/performance.md, \"More threads than CPUs\"); use --threads {} or fewer",
      threads, cpus, cpus);
}

}  // namespace slurry
