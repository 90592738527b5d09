// vcpu_probe: are this machine's CPUs equally fast right now? (docs/performance.md, "The two
// vCPUs").
//
// Why: on the 2-vCPU VM the team measures on, one vCPU is at times much slower than the other,
// and not at arithmetic: in session 11 this probe's L2 triad ratio went between 0.57 and 1.00
// within minutes while its arithmetic ratio stayed at 0.96-1.00. A static split of a threaded
// pass (what bit-identical threaded runs need) then waits for the slow CPU, so a 2-thread
// speed-up measured in that state says more about the host than about slurry. Run this before
// (and after) timing 2-thread runs, and quote its line with them.
//
// What: on each CPU of the affinity mask in turn (pinned), then on all at once (one thread per
// CPU): a triad a = b + s c over a working set that fits the L2 (256 KiB) and one that does not
// (8 MiB), in GB/s, and an arithmetic loop of 16 independent multiply-adds, in Gflop/s.
//   build/default/vcpu_probe            the table and the slowest/fastest ratios
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

bool pin_to(int cpu) {
  cpu_set_t s;
  CPU_ZERO(&s);
  CPU_SET(cpu, &s);
  return sched_setaffinity(0, sizeof s, &s) == 0;
}

// GB/s of a = b + s c over three arrays of `bytes` in all, repeated for about 0.2 s.
double triad(std::size_t bytes) {
  const std::size_t n = bytes / (3 * sizeof(double));
  std::vector<double> a(n, 1.0), b(n, 2.0), c(n, 3.0);
  const double s = 1e-9;
  long reps = 0;
  const double t0 = now();
  double t = 0;
  do {
    for (int r = 0; r < 16; ++r) {
      for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + s * c[i];
      std::swap(a, b);
    }
    reps += 16;
    t = now() - t0;
  } while (t < 0.2);
  volatile double sink = a[n / 2];
  (void)sink;
  return static_cast<double>(reps) * static_cast<double>(3 * n * sizeof(double)) / t / 1e9;
}

// Gflop/s of 16 independent x = x * c + d chains (two flops each), about 0.2 s.
double arithmetic() {
  double x[16];
  for (int i = 0; i < 16; ++i) x[i] = i;
  long reps = 0;
  const double t0 = now();
  double t = 0;
  do {
    for (int r = 0; r < 1 << 20; ++r)
      for (double& v : x) v = v * 0.9999999 + 1e-9;
    reps += 1 << 20;
    t = now() - t0;
  } while (t < 0.2);
  double sum = 0;
  for (double v : x) sum += v;
  volatile double sink = sum;
  (void)sink;
  return static_cast<double>(reps) * 32.0 / t / 1e9;
}

struct Rates {
  double l2 = 0, l3 = 0, flops = 0;
};

Rates measure(int cpu) {
  Rates r;
  if (!pin_to(cpu)) return r;
  r.l2 = triad(256 << 10);
  r.l3 = triad(8 << 20);
  r.flops = arithmetic();
  return r;
}

}  // namespace

int main() {
  cpu_set_t mask;
  if (sched_getaffinity(0, sizeof mask, &mask) != 0) {
    std::fprintf(stderr, "vcpu_probe: cannot read the affinity mask\n");
    return 1;
  }
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &mask)) cpus.push_back(c);
  std::printf("%-10s %4s %14s %14s %12s\n", "mode", "cpu", "L2 triad GB/s", "8 MiB GB/s", "Gflop/s");
  const auto print = [](const char* mode, int cpu, const Rates& r) {
    std::printf("%-10s %4d %14.1f %14.1f %12.2f\n", mode, cpu, r.l2, r.l3, r.flops);
  };
  std::vector<Rates> alone(cpus.size()), together(cpus.size());
  for (std::size_t k = 0; k < cpus.size(); ++k) {
    alone[k] = measure(cpus[k]);
    print("alone", cpus[k], alone[k]);
  }
  {
    std::vector<std::thread> team;
    for (std::size_t k = 0; k < cpus.size(); ++k) team.emplace_back([&, k] { together[k] = measure(cpus[k]); });
    for (std::thread& t : team) t.join();
  }
  for (std::size_t k = 0; k < cpus.size(); ++k) print("together", cpus[k], together[k]);
  const auto ratio = [](const std::vector<Rates>& v, double Rates::*m) {
    double lo = 1e300, hi = 0;
    for (const Rates& r : v) {
      lo = std::min(lo, r.*m);
      hi = std::max(hi, r.*m);
    }
    return hi > 0 ? lo / hi : 0.0;
  };
  std::printf("slowest / fastest CPU, together: L2 triad %.2f, 8 MiB triad %.2f, arithmetic %.2f\n",
              ratio(together, &Rates::l2), ratio(together, &Rates::l3), ratio(together, &Rates::flops));
  return 0;
}
