// SPDX-License-Identifier: MIT
#pragma once
// The MPI world as the tuner sees it. pneutune builds with MPI when CMake finds it (optional);
// MPI is initialized only when the process was started by an MPI launcher (mpirun, mpiexec, srun
// with PMI/PMIx), so the same binary run directly is rank 0 of 1 and never touches MPI: no
// singleton start-up, no network probing, behaviour exactly as without MPI.

#include <functional>

namespace pneutune::tune {

/// True when pneutune was built with MPI (CMake found MPI's C++ component).
bool MpiBuilt();

/// This process's place in the MPI world.
struct MpiWorld {
  int rank = 0;
  int size = 1;
  bool parallel() const { return size > 1; }
  bool root() const { return rank == 0; }
};

/// The world of the current process: the one an MpiSession initialized, else rank 0 of 1.
MpiWorld CurrentMpiWorld();

/// True if an MPI launcher started this process (OMPI_COMM_WORLD_SIZE, PMIX_RANK, PMI_RANK or
/// PMI_SIZE is set in the environment).
bool LaunchedByMpi();

/// Initializes MPI (MPI_THREAD_FUNNELED: only the main thread calls MPI, the scenario threads
/// do not) for its lifetime when built with MPI and LaunchedByMpi(); finalizes on destruction.
/// One session per process; a second one is rank 0 of 1 and does nothing.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  MpiWorld world() const { return world_; }
  /// In a parallel run, ends every rank with `code` (MPI_Abort): the other ranks may be waiting
  /// for a round that will never come. Returns (does nothing) otherwise.
  void AbortIfParallel(int code) const;

 private:
  MpiWorld world_;
  bool initialized_ = false;
};

/// Runs `body` inside an MpiSession. An exception on any rank of a parallel run prints its
/// message (prefixed with the rank) and aborts every rank with the exit code the app would give
/// it (2 for InputError, 3 otherwise); in a serial run the exception propagates unchanged.
void RunWithMpi(const std::function<void()>& body);

}  // namespace pneutune::tune
