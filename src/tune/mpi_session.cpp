// SPDX-License-Identifier: MIT
#include "pneutune/tune/mpi_session.h"

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "pneutune/io/error.h"

#ifdef PNEUTUNE_HAVE_MPI
#include <mpi.h>
#endif

namespace pneutune::tune {
namespace {
MpiWorld g_world;  // set by the one active MpiSession; main thread only
#ifdef PNEUTUNE_HAVE_MPI
bool g_session_active = false;
#endif
}  // namespace

bool MpiBuilt() {
#ifdef PNEUTUNE_HAVE_MPI
  return true;
#else
  return false;
#endif
}

MpiWorld CurrentMpiWorld() { return g_world; }

bool LaunchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(v) != nullptr) return true;
  }
  return false;
}

MpiSession::MpiSession() {
#ifdef PNEUTUNE_HAVE_MPI
  if (g_session_active || !LaunchedByMpi()) return;
  int already = 0;
  MPI_Initialized(&already);
  if (!already) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    initialized_ = true;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &world_.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &world_.size);
  g_world = world_;
  g_session_active = true;
#endif
}

MpiSession::~MpiSession() {
#ifdef PNEUTUNE_HAVE_MPI
  if (!g_session_active || (world_.size == 1 && !initialized_)) return;
  g_world = MpiWorld{};
  g_session_active = false;
  if (initialized_) MPI_Finalize();
#endif
}

void MpiSession::AbortIfParallel(int code) const {
#ifdef PNEUTUNE_HAVE_MPI
  if (world_.parallel()) {
    std::fflush(stdout);
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
  }
#else
  (void)code;
#endif
}

void RunWithMpi(const std::function<void()>& body) {
  MpiSession session;
  const MpiWorld w = session.world();
  if (!w.parallel()) {
    body();
    return;
  }
  try {
    body();
  } catch (const InputError& e) {
    std::fprintf(stderr, "pneutune-tune: error (MPI rank %d of %d): %s\n", w.rank, w.size, e.what());
    session.AbortIfParallel(2);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pneutune-tune: internal error (MPI rank %d of %d): %s\n", w.rank, w.size, e.what());
    session.AbortIfParallel(3);
  }
}

}  // namespace pneutune::tune
