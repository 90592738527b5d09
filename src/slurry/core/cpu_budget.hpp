#pragma once
// How many CPUs this process can run on at once, and what to say when asked for more threads.
//
// Why: the threaded step meets at a spinning barrier (team_barrier.hpp) several times per step,
// and the coupling's loops at OpenMP's own. With more threads than CPUs, a thread that waits
// spins on the CPU its partner needs: granular on 2 CPUs ran 4 threads at 0.35x of 2 threads'
// speed with OpenMP's default waits and at 0.03x with OMP_WAIT_POLICY=active
// (docs/performance.md, "More threads than CPUs"). The CPUs a process may use are fewer than
// omp_get_num_procs() says where a container or batch system sets a CPU quota (cgroups), which
// the affinity mask does not show: a 2-CPU quota on a 16-core host would start 16 threads.
#include <optional>
#include <string>
#include <string_view>

namespace slurry {

// CPUs of a cgroup v2 quota line (/sys/fs/cgroup/cpu.max: "QUOTA PERIOD" in microseconds, QUOTA
// "max" when unlimited), rounded up; nullopt when unlimited or unreadable.
std::optional<int> cpus_of_cgroup_v2(std::string_view cpu_max);
// The same for cgroup v1 (cpu.cfs_quota_us, -1 when unlimited, and cpu.cfs_period_us).
std::optional<int> cpus_of_cgroup_v1(long quota_us, long period_us);

// The CPUs this process can use: omp_get_num_procs() (the affinity mask), fewer where the
// process's cgroup sets a CPU quota. At least 1. Read once, on the first call.
int usable_cpus();

// "" when `threads` fit in `cpus`; otherwise a warning naming the setting, the value, the CPUs
// and what to use instead.
std::string oversubscription_warning(int threads, int cpus);

}  // namespace slurry
