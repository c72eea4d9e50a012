// The processes of one ftnav command: one, or the ranks of an MPI job (`mpirun -np K ftnav
// ...`, docs/scale-out.md). Built with MPI (CMake option FTNAV_MPI), the tool starts MPI when
// mpirun (or srun) launched it; without, a world of one that refuses to be one of K copies.
//
// Only rank 0 writes and prints. Every message goes through the main thread
// (MPI_THREAD_FUNNELED): a rank's cases run on its own threads.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "ftnav/split.hpp"
#include "ftnav/suite.hpp"

namespace ftnav::cluster {

struct World {
  int rank = 0;        ///< this process, 0 .. size - 1
  int size = 1;        ///< the processes of the command
  int local_size = 1;  ///< of those, the ones on this machine (they share its cores)
  bool mpi = false;    ///< MPI was started (launched by mpirun, in a build with MPI)
};

/// Starts MPI if the environment says an MPI launcher started this process (Open MPI's
/// OMPI_COMM_WORLD_SIZE, PMIx's PMIX_RANK, PMI's PMI_SIZE) and checks that every rank runs the
/// same executable (the SHA-256 of its bytes). Throws IoError naming the first rank that
/// differs (rank 0 reports it); InputError when launched as one of K > 1 copies by a build
/// without MPI. Call once, before anything else.
World start(int& argc, char**& argv);

/// The world start() made (one process before it).
const World& world();

/// The world's processes as the Comm of a run split across them (src/domain.hpp); without
/// MPI, a world of one talking to itself.
split::Comm& comm();

/// While it lives (a run split across the ranks), SIGTERM, which mpirun sends every rank when
/// one dies or it is stopped, ends this rank at once: rank 0 says so in one line, temporary files
/// are removed, exit 1. Nothing in a world of one.
class JobGuard {
 public:
  JobGuard();
  ~JobGuard();
  JobGuard(const JobGuard&) = delete;
  JobGuard& operator=(const JobGuard&) = delete;

 private:
  void (*before_)(int) = nullptr;  ///< the handler before
  bool installed_ = false;
};

/// Ends MPI (once every rank has finished its command). Nothing without MPI.
void stop();

/// Ends every rank at once with `code`, after this one said why: for a failure that the others
/// cannot learn by message.
[[noreturn]] void abort_all(int code);

/// run_suite (suite.hpp) over the ranks: rank 0 hands out the runs one at a time to whichever
/// rank asks first (a rank asks once per free thread), runs some on its own threads and
/// returns every result, in the order of a single process; the other ranks return nothing.
/// jobs: threads per rank (0: the machine's cores shared by its ranks). progress is called on
/// rank 0 after every run, wherever it ran. An error in one run (on any rank) stops handing
/// out runs; once every rank has finished the run it had, rank 0 throws it and the others
/// return nothing.
std::vector<CaseResult> run_suite(const std::vector<SuiteCase>& cases, const std::vector<std::string>& controllers,
                                  unsigned jobs,
                                  const std::function<void(std::size_t, std::size_t, const CaseResult&)>& progress);

}  // namespace ftnav::cluster
