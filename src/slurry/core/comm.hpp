#pragma once
// The communicator between the ranks of a distributed run (docs/mpi.md), with a serial
// fallback: built without MPI, or started without mpirun, a process is one rank of one and
// every reduction is the identity. The engine only sees this class; core/comm.cpp alone
// includes mpi.h, so the MPI and the serial builds share every other file.
//
// Everything here is collective over the ranks of the communicator (all ranks call it, in the
// same order) except rank()/size(). Data travel as doubles: ids and species are exact in a
// double (below 2^53), and one buffer type keeps the packing code simple.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace slurry {

class Comm {
 public:
  // The process's communicator: MPI_COMM_WORLD when MPI was initialised (MpiSession), else a
  // one-rank communicator.
  static const Comm& world();
  // A one-rank communicator (every collective the identity), e.g. to run a case whole on one
  // rank of a distributed job.
  static const Comm& self();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }
  bool distributed() const { return size_ > 1; }
  // Ranks on this node (they share its cores): the launcher's count, 1 if it gives none.
  int local_size() const;

  // In-place global sums / maxima (MPI_Allreduce); no-ops on one rank.
  void sum(std::span<double> v) const;
  double sum(double v) const;
  long long sum(long long v) const;
  double max(double v) const;
  void max(std::span<double> v) const;  // element by element
  bool any(bool v) const;
  void broadcast(std::string& s, int from = 0) const;

  // Point-to-point exchange with `partners` (distinct ranks other than this one; the relation
  // must be symmetric: each partner lists this rank and sends to it in the same call).
  // send[k] goes to partners[k]; recv[k] receives what partners[k] sent. With sizes_known the
  // caller has sized recv[k] (the per-step ghost update); otherwise the sizes travel first.
  void exchange(std::span<const int> partners, const std::vector<std::vector<double>>& send,
                std::vector<std::vector<double>>& recv, bool sizes_known) const;

  // The concatenation of every rank's `mine`, in rank order, on rank `to` (empty elsewhere).
  std::vector<double> gather(std::span<const double> mine, int to = 0) const;

 private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
  friend class MpiSession;
};

// MPI for the life of main(): initialised only when the process was started by a launcher
// (mpirun/srun set OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_RANK), so that a plain `slurry ...`
// (and the child runs of `slurry sweep`) never pays for MPI_Init nor depends on it.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  // Ends every rank at once after an error on one of them (MPI_Abort); exit() on one rank.
  [[noreturn]] static void abort_all(int status);

 private:
  bool active_ = false;
};

// True when this binary was built with MPI.
bool built_with_mpi();

}  // namespace slurry
