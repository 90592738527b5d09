#pragma once
// OpenMP loops over particles run in parallel only above this many particles: below it the
// fork/join and barrier costs exceed the work (measured: a 300-particle case ran 10x slower on
// 2 threads of a loaded machine than on 1).
#include <cstddef>

namespace slurry {
inline constexpr std::size_t kParallelThreshold = 2048;
}
