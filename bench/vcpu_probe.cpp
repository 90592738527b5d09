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
// Then, for the first two CPUs, the cost of handing data over between them (session 13): each
// writes its own block of B bytes (as a thread's kick-drift writes its rows), both meet at a
// spinning barrier, each reads the other's block (as the pair pass reads the partners in the
// other thread's rows), both meet again; the microseconds per round against the same writes and
// reads of one's own block on one CPU. The difference is what a threaded step pays per step for
// the rows the two threads share (docs/performance.md, "Session 13: what two cores pay for the
// rows they share").
//   build/default/vcpu_probe            the table, the hand-over, then (the last line, which
//                                       bench/compare/run quotes) the slowest/fastest ratios
#include <sched.h>

#include <algorithm>
#include <atomic>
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

// Two threads meeting: a counter and a generation, spinning (as core/team_barrier.hpp).
struct SpinBarrier {
  std::atomic<int> count{0}, generation{0};
  void arrive_and_wait() {
    const int g = generation.load(std::memory_order_acquire);
    if (count.fetch_add(1, std::memory_order_acq_rel) == 1) {
      count.store(0, std::memory_order_relaxed);
      generation.store(g + 1, std::memory_order_release);
    } else {
      while (generation.load(std::memory_order_acquire) == g) {
      }
    }
  }
};

// Adds 1e-9 to each of the n doubles (the writes), then their sum in four chains (the reads).
void write_block(double* v, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) v[i] += 1e-9;
}
double read_block(const double* v, std::size_t n) {
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  for (std::size_t i = 0; i + 4 <= n; i += 4) {
    s0 += v[i];
    s1 += v[i + 1];
    s2 += v[i + 2];
    s3 += v[i + 3];
  }
  return s0 + s1 + s2 + s3;
}

// Microseconds per round of the hand-over (above) of `bytes` each way between CPUs a and b, and
// of the same writes and reads of its own block on CPU a alone.
std::pair<double, double> hand_over(int a, int b, std::size_t bytes) {
  const std::size_t n = bytes / sizeof(double);
  constexpr int kRounds = 4000;
  std::vector<double> block_a(n + 64, 1.0), block_b(n + 64, 1.0);  // apart by more than a line
  double* blocks[2] = {block_a.data(), block_b.data()};
  SpinBarrier meet;
  double sink[2] = {0, 0};
  const auto side = [&](int t) {
    pin_to(t == 0 ? a : b);
    for (int r = 0; r < kRounds; ++r) {
      write_block(blocks[t], n);
      meet.arrive_and_wait();
      sink[t] += read_block(blocks[1 - t], n);
      meet.arrive_and_wait();
    }
  };
  const double t0 = now();
  std::thread other(side, 1);
  side(0);
  other.join();
  const double shared = (now() - t0) / kRounds * 1e6;
  pin_to(a);
  const double t1 = now();
  for (int r = 0; r < kRounds; ++r) {
    write_block(blocks[0], n);
    sink[0] += read_block(blocks[0], n);
  }
  const double local = (now() - t1) / kRounds * 1e6;
  volatile double keep = sink[0] + sink[1];
  (void)keep;
  return {shared, local};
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
  if (cpus.size() >= 2) {
    std::printf("hand-over between CPUs %d and %d, us per round (each writes its block, reads the other's):\n",
                cpus[0], cpus[1]);
    for (const std::size_t kib : {4, 16, 36, 72}) {
      const auto [shared, local] = hand_over(cpus[0], cpus[1], kib << 10);
      std::printf("  %3zu KiB each way: %7.2f us (one CPU, its own block: %6.2f us; the hand-over costs %6.2f us)\n",
                  kib, shared, local, shared - local);
    }
  }
  std::printf("slowest / fastest CPU, together: L2 triad %.2f, 8 MiB triad %.2f, arithmetic %.2f\n",
              ratio(together, &Rates::l2), ratio(together, &Rates::l3), ratio(together, &Rates::flops));
  return 0;
}
