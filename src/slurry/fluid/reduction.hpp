#pragma once
// Global reductions of the fluid solver. Every sum or maximum over the fluid cells goes through
// these two functions, so that a domain-decomposed build replaces exactly them by
// MPI_Allreduce (MPI_SUM / MPI_MAX) over the ranks. In the serial/OpenMP build a rank's value
// is already the global one.

namespace slurry {

inline double global_sum(double local_sum) { return local_sum; }
inline double global_max(double local_max) { return local_max; }

}  // namespace slurry
