// The cluster (cluster.hpp) of a build without MPI (FTNAV_MPI=OFF): a world of one process,
// which refuses to be one of the K copies that mpirun would start.
#include <cstdlib>
#include <string>

#include "cluster.hpp"
#include "ftnav/error.hpp"

namespace ftnav::cluster {

namespace {
World g_world;
}

World start(int&, char**&) {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const char* n = std::getenv(v); n && std::atoi(n) > 1) {
      // only the first copy says so (main prints rank 0's errors)
      for (const char* r : {"OMPI_COMM_WORLD_RANK", "PMI_RANK"})
        if (const char* k = std::getenv(r)) g_world.rank = std::atoi(k);
      throw InputError("command line", "mpirun",
                       "this ftnav was built without MPI (FTNAV_MPI=OFF, or Open MPI not found), so " + std::string(n) +
                           " copies would each run the whole command; build with libopenmpi-dev installed");
    }
  return g_world;
}

const World& world() { return g_world; }

namespace {
// one process: what it sends, it receives
class SelfComm final : public split::Comm {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  std::vector<std::string> exchange(const std::vector<std::string>& to) override { return to; }
  std::vector<std::string> allgather(const std::string& mine) override { return {mine}; }
  std::vector<std::string> gather(const std::string& mine) override { return {mine}; }
};
}  // namespace

JobGuard::JobGuard() = default;
JobGuard::~JobGuard() = default;

split::Comm& comm() {
  static SelfComm c;
  return c;
}

void stop() {}

void abort_all(int code) { std::_Exit(code); }

std::vector<CaseResult> run_suite(const std::vector<SuiteCase>& cases, const std::vector<std::string>& controllers,
                                  unsigned jobs,
                                  const std::function<void(std::size_t, std::size_t, const CaseResult&)>& progress) {
  return ftnav::run_suite(cases, controllers, jobs, progress);
}

}  // namespace ftnav::cluster
