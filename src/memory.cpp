#include "ftnav/memory.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <string>

namespace ftnav {

namespace {

// a field of /proc/self/status or /proc/meminfo in kB, as bytes; SIZE_MAX if absent
std::size_t proc_field(const char* file, const std::string& name) {
  std::ifstream in(file);
  std::string key;
  std::size_t kb = 0;
  while (in >> key) {
    if (key == name + ":" && in >> kb) return kb * 1024;
    in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
  }
  return std::numeric_limits<std::size_t>::max();
}

}  // namespace

std::size_t memory_available() {
  std::size_t avail = proc_field("/proc/meminfo", "MemAvailable");
  rlimit lim{};
  if (getrlimit(RLIMIT_AS, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY) {
    const std::size_t used = proc_field("/proc/self/status", "VmSize");
    const auto cap = static_cast<std::size_t>(lim.rlim_cur);
    avail = std::min(avail, used == std::numeric_limits<std::size_t>::max() || used > cap ? 0 : cap - used);
  }
  return avail;
}

std::size_t run_memory_estimate(std::size_t n, std::size_t m, int dimension) {
  // [B per agent]: the run's arrays (about 250 B in 2D) and, at their peak, the JSON documents of
  // scenario.json and summary.json (nlohmann's DOM, some 500 B per agent): an allocation that
  // fails inside the JSON library aborts the process (its destructors allocate, noexcept)
  const std::size_t kinetic = dimension == 3 ? 1300 : 1000, fixed = 300;
  return n * kinetic + m * fixed;
}

std::size_t address_space_in_use() {
  const std::size_t used = proc_field("/proc/self/status", "VmSize");
  return used == std::numeric_limits<std::size_t>::max() ? 0 : used;
}

void set_memory_limit(std::size_t bytes) {
  rlimit lim{};
  getrlimit(RLIMIT_AS, &lim);
  lim.rlim_cur = static_cast<rlim_t>(bytes);
  if (lim.rlim_max != RLIM_INFINITY) lim.rlim_cur = std::min(lim.rlim_cur, lim.rlim_max);
  setrlimit(RLIMIT_AS, &lim);
}

}  // namespace ftnav
