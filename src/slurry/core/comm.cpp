#include "slurry/core/comm.hpp"

#include <cstdlib>
#include <stdexcept>

#ifdef SLURRY_HAVE_MPI
// The C API only: OpenMPI's and MPICH's mpi.h otherwise pull in the deprecated C++ bindings,
// which need libmpi_cxx at link time.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace slurry {
namespace {
Comm& world_instance() {
  static Comm c;
  return c;
}
}  // namespace

const Comm& Comm::world() { return world_instance(); }
const Comm& Comm::self() {
  static const Comm c;
  return c;
}

int Comm::local_size() const {
  if (size_ == 1) return 1;
  for (const char* v : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS", "SLURM_NTASKS_PER_NODE"})
    if (const char* s = std::getenv(v)) {
      const int n = std::atoi(s);
      if (n > 0) return n;
    }
  return 1;
}

bool built_with_mpi() {
#ifdef SLURRY_HAVE_MPI
  return true;
#else
  return false;
#endif
}

#ifdef SLURRY_HAVE_MPI

namespace {
void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI error in ") + what);
}
bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}
}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  if (!launched_by_mpirun()) return;
  int provided = 0;
  // FUNNELED: OpenMP threads run inside a rank, only the main thread calls MPI.
  check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  active_ = true;
  Comm& w = world_instance();
  MPI_Comm_rank(MPI_COMM_WORLD, &w.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &w.size_);
  w.mpi_ = true;
}

MpiSession::~MpiSession() {
  if (active_) MPI_Finalize();
}

void MpiSession::abort_all(int status) {
  int init = 0;
  MPI_Initialized(&init);
  if (init && world_instance().size() > 1) MPI_Abort(MPI_COMM_WORLD, status);
  std::exit(status);
}

void Comm::sum(std::span<double> v) const {
  if (!mpi_ || size_ == 1 || v.empty()) return;
  check(MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD),
        "MPI_Allreduce");
}

double Comm::sum(double v) const {
  sum(std::span<double>(&v, 1));
  return v;
}

long long Comm::sum(long long v) const {
  if (!mpi_ || size_ == 1) return v;
  check(MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce");
  return v;
}

void Comm::max(std::span<double> v) const {
  if (!mpi_ || size_ == 1 || v.empty()) return;
  check(MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD),
        "MPI_Allreduce");
}

double Comm::max(double v) const {
  if (!mpi_ || size_ == 1) return v;
  check(MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
  return v;
}

bool Comm::any(bool v) const {
  if (!mpi_ || size_ == 1) return v;
  int x = v ? 1 : 0;
  check(MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD), "MPI_Allreduce");
  return x != 0;
}

void Comm::broadcast(std::string& s, int from) const {
  if (!mpi_ || size_ == 1) return;
  long long n = static_cast<long long>(s.size());
  check(MPI_Bcast(&n, 1, MPI_LONG_LONG, from, MPI_COMM_WORLD), "MPI_Bcast");
  s.resize(static_cast<std::size_t>(n));
  if (n > 0) check(MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, from, MPI_COMM_WORLD), "MPI_Bcast");
}

void Comm::exchange(std::span<const int> partners, const std::vector<std::vector<double>>& send,
                    std::vector<std::vector<double>>& recv, bool sizes_known) const {
  const std::size_t np = partners.size();
  recv.resize(np);
  if (np == 0) return;
  std::vector<MPI_Request> req(2 * np);
  constexpr int kSizeTag = 701, kDataTag = 702;
  if (!sizes_known) {
    std::vector<long long> out(np), in(np);
    for (std::size_t k = 0; k < np; ++k) {
      out[k] = static_cast<long long>(send[k].size());
      check(MPI_Irecv(&in[k], 1, MPI_LONG_LONG, partners[k], kSizeTag, MPI_COMM_WORLD, &req[2 * k]), "MPI_Irecv");
      check(MPI_Isend(&out[k], 1, MPI_LONG_LONG, partners[k], kSizeTag, MPI_COMM_WORLD, &req[2 * k + 1]), "MPI_Isend");
    }
    check(MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
    for (std::size_t k = 0; k < np; ++k) recv[k].resize(static_cast<std::size_t>(in[k]));
  }
  for (std::size_t k = 0; k < np; ++k) {
    check(MPI_Irecv(recv[k].data(), static_cast<int>(recv[k].size()), MPI_DOUBLE, partners[k], kDataTag, MPI_COMM_WORLD,
                    &req[2 * k]),
          "MPI_Irecv");
    check(MPI_Isend(send[k].data(), static_cast<int>(send[k].size()), MPI_DOUBLE, partners[k], kDataTag, MPI_COMM_WORLD,
                    &req[2 * k + 1]),
          "MPI_Isend");
  }
  check(MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
}

std::vector<double> Comm::gather(std::span<const double> mine, int to) const {
  if (!mpi_ || size_ == 1) return {mine.begin(), mine.end()};
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(size_), displs(size_);
  check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, to, MPI_COMM_WORLD), "MPI_Gather");
  std::vector<double> all;
  if (rank_ == to) {
    int total = 0;
    for (int r = 0; r < size_; ++r) {
      displs[r] = total;
      total += counts[r];
    }
    all.resize(static_cast<std::size_t>(total));
  }
  check(MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, to, MPI_COMM_WORLD),
        "MPI_Gatherv");
  return all;
}

#else  // serial build: one rank, every collective the identity

MpiSession::MpiSession(int&, char**&) {}
MpiSession::~MpiSession() = default;
void MpiSession::abort_all(int status) { std::exit(status); }
void Comm::sum(std::span<double>) const {}
double Comm::sum(double v) const { return v; }
long long Comm::sum(long long v) const { return v; }
double Comm::max(double v) const { return v; }
void Comm::max(std::span<double>) const {}
bool Comm::any(bool v) const { return v; }
void Comm::broadcast(std::string&, int) const {}
void Comm::exchange(std::span<const int> partners, const std::vector<std::vector<double>>&,
                    std::vector<std::vector<double>>& recv, bool) const {
  if (!partners.empty()) throw std::logic_error("Comm::exchange: partners on a one-rank communicator");
  recv.clear();
}
std::vector<double> Comm::gather(std::span<const double> mine, int) const { return {mine.begin(), mine.end()}; }

#endif

}  // namespace slurry
