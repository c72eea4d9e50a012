// The cluster (cluster.hpp) on MPI: start and the build check, and the suite spread over the
// ranks.
//
// The suite's protocol, one message pair per run. A rank with J threads sends J requests; each
// later request carries the run it finished (its index, a status, the result or the error):
//     rank r -> 0, kRequest: int64 finished (-1: none), uint8 status, bytes
//     0 -> rank r, kAssign:  int64 next run (-1: no more; the thread retires)
// Rank 0 polls (MPI_Iprobe, then 1 ms of sleep) so that its own threads keep its cores; the
// other ranks wait for replies in MPI_Recv, only ever for one that comes at once.
#include <mpi.h>
#include <sched.h>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <limits>
#include <mutex>
#include <new>
#include <optional>
#include <thread>

#include "cluster.hpp"
#include "ftnav/error.hpp"
#include "ftnav/output.hpp"
#include "pack.hpp"
#include "sha256.hpp"

namespace ftnav::cluster {

namespace {

World g_world;

constexpr int kRequest = 1, kAssign = 2, kGather = 3;

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

// the SHA-256 of this process's executable: ranks of one job must run the same build
std::string executable_digest() {
  std::ifstream in("/proc/self/exe", std::ios::binary);
  Sha256 h;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) h.update(buf, static_cast<std::size_t>(in.gcount()));
  return h.hex_digest();
}

void check_same_build() {
  const std::string mine = executable_digest();  // 64 hex digits
  std::vector<char> all(static_cast<std::size_t>(g_world.size) * 64);
  MPI_Allgather(mine.data(), 64, MPI_CHAR, all.data(), 64, MPI_CHAR, MPI_COMM_WORLD);
  for (int r = 1; r < g_world.size; ++r) {
    const std::string theirs(all.data() + static_cast<std::ptrdiff_t>(r) * 64, 64);
    const std::string first(all.data(), 64);
    if (theirs != first)
      throw IoError("MPI: rank " + std::to_string(r) + " runs another build of ftnav than rank 0 (its executable's SHA-256 " +
                    theirs.substr(0, 12) + "... against " + first.substr(0, 12) + "...): install one build on every node");
  }
}

// What a finished run sends: its status and its result, or its error.
enum class Status : std::uint8_t { kNone = 0, kResult = 1, kInputError = 2, kOtherError = 3 };

struct Outcome {
  std::int64_t run = -1;  ///< the run's index, -1 for none
  Status status = Status::kNone;
  std::string bytes;      ///< a packed result, or an error's text
};

std::string straight_lines_bytes(const std::vector<double>& v) {
  if (v.empty()) return {};  // its data() may be null
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
}

// runs run k and says how it went
Outcome run_one(const std::vector<SuiteCase>& cases, const std::vector<std::string>& controllers, std::int64_t k) {
  Outcome o;
  o.run = k;
  const auto u = static_cast<std::size_t>(k);
  try {
    const CaseResult r = run_case(cases[u / controllers.size()], controllers[u % controllers.size()]);
    const std::string summary = pack(r.summary);
    const std::uint64_t n = summary.size();
    o.bytes.append(reinterpret_cast<const char*>(&n), sizeof n);
    o.bytes += summary;
    o.bytes += straight_lines_bytes(r.straight_line_of);
    o.status = Status::kResult;
  } catch (const InputError& e) {
    o.status = Status::kInputError, o.bytes = e.what();
  } catch (const std::exception& e) {
    o.status = Status::kOtherError, o.bytes = e.what();
  }
  return o;
}

void send_outcome(const Outcome& o) {
  std::string msg(sizeof o.run + 1, '\0');
  std::memcpy(msg.data(), &o.run, sizeof o.run);
  msg[sizeof o.run] = static_cast<char>(o.status);
  msg += o.bytes;
  MPI_Send(msg.data(), static_cast<int>(msg.size()), MPI_BYTE, 0, kRequest, MPI_COMM_WORLD);
}

std::int64_t receive_assignment() {
  std::int64_t k = -1;
  MPI_Recv(&k, 1, MPI_INT64_T, 0, kAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return k;
}

// A rank other than 0: J threads, each running what rank 0 assigns it until it says -1.
void serve(const std::vector<SuiteCase>& cases, const std::vector<std::string>& controllers, unsigned jobs) {
  std::mutex m;
  std::condition_variable cv;
  std::vector<Outcome> finished;  // by the threads, for the main thread to send
  std::vector<std::thread> threads;
  std::size_t running = 0;
  auto start_run = [&](std::int64_t k) {
    ++running;
    threads.emplace_back([&, k] {
      Outcome o = run_one(cases, controllers, k);
      std::lock_guard lock(m);
      finished.push_back(std::move(o));
      cv.notify_one();
    });
  };
  for (unsigned j = 0; j < jobs; ++j) {
    send_outcome({});
    if (const std::int64_t k = receive_assignment(); k >= 0) start_run(k);
  }
  while (running > 0) {
    std::vector<Outcome> done;
    {
      std::unique_lock lock(m);
      cv.wait(lock, [&] { return !finished.empty(); });
      done.swap(finished);
    }
    for (const Outcome& o : done) {
      --running;
      send_outcome(o);
      if (const std::int64_t k = receive_assignment(); k >= 0) start_run(k);
    }
  }
  for (auto& t : threads) t.join();
}

// Rank 0's side: the runs handed out, the results gathered, the first error kept.
class Coordinator {
 public:
  Coordinator(const std::vector<SuiteCase>& cases, const std::vector<std::string>& controllers,
              std::vector<std::size_t> order,
              const std::function<void(std::size_t, std::size_t, const CaseResult&)>& progress)
      : cases_(cases), controllers_(controllers), order_(std::move(order)), progress_(progress),
        total_(cases.size() * controllers.size()), results_(total_) {}

  /// The next run to hand out (check_suite's order: the largest first), -1 when there is none
  /// (all handed out, or an error).
  std::int64_t next() {
    const std::size_t q = next_++;
    return q < total_ && !failed_ ? static_cast<std::int64_t>(order_[q]) : -1;
  }

  /// A finished run, from any thread.
  void take(const Outcome& o, int rank) {
    std::lock_guard lock(m_);
    if (o.status == Status::kNone) return;
    if (o.status != Status::kResult) return fail(o, rank);
    try {
      store(o);
    } catch (const std::exception& e) {  // bytes that are not a result: a bug, said as one
      fail({o.run, Status::kOtherError, "MPI: the result of run " + std::to_string(o.run) + ": " + e.what()}, rank);
    }
  }

  /// The results in order, or the first error thrown as its kind.
  std::vector<CaseResult> finish() {
    if (!failed_) return std::move(results_);
    const std::string where = error_rank_ == 0 ? std::string() : " (on MPI rank " + std::to_string(error_rank_) + ")";
    if (error_.status == Status::kInputError) throw InputError("command line", "suite", error_.bytes + where);
    throw IoError(error_.bytes + where);
  }

  const std::vector<SuiteCase>& cases() const { return cases_; }
  const std::vector<std::string>& controllers() const { return controllers_; }

 private:
  // (m_ held) the first error is kept; no run is handed out after it
  void fail(const Outcome& o, int rank) {
    if (!failed_) error_ = o, error_rank_ = rank;
    failed_ = true;
  }

  // (m_ held) run o.run's result, unpacked into its place: the summary's length, the summary,
  // then the straight-line distances
  void store(const Outcome& o) {
    const auto k = static_cast<std::size_t>(o.run);
    std::uint64_t n = 0;
    if (k >= total_ || o.bytes.size() < sizeof n) throw IoError("not a result");
    std::memcpy(&n, o.bytes.data(), sizeof n);
    if (n > o.bytes.size() - sizeof n) throw IoError("a summary longer than its message");
    CaseResult& r = results_[k];
    r.spec = cases_[k / controllers_.size()];
    r.controller = controllers_[k % controllers_.size()];
    r.summary = unpack_summary(std::string_view(o.bytes).substr(sizeof n, n));
    const std::string_view lines = std::string_view(o.bytes).substr(sizeof n + n);
    r.straight_line_of.resize(lines.size() / sizeof(double));
    if (!r.straight_line_of.empty())
      std::memcpy(r.straight_line_of.data(), lines.data(), r.straight_line_of.size() * sizeof(double));
    if (progress_) progress_(++done_, total_, r);
  }

  const std::vector<SuiteCase>& cases_;
  const std::vector<std::string>& controllers_;
  const std::vector<std::size_t> order_;
  const std::function<void(std::size_t, std::size_t, const CaseResult&)>& progress_;
  std::size_t total_;
  std::vector<CaseResult> results_;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> failed_{false};
  std::mutex m_;
  std::size_t done_ = 0;
  Outcome error_;
  int error_rank_ = 0;
};

Outcome receive_outcome(int& from) {
  MPI_Status st;
  MPI_Probe(MPI_ANY_SOURCE, kRequest, MPI_COMM_WORLD, &st);
  int bytes = 0;
  MPI_Get_count(&st, MPI_BYTE, &bytes);
  std::string msg(static_cast<std::size_t>(bytes), '\0');
  MPI_Recv(msg.data(), bytes, MPI_BYTE, st.MPI_SOURCE, kRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  from = st.MPI_SOURCE;
  Outcome o;
  std::memcpy(&o.run, msg.data(), sizeof o.run);
  o.status = static_cast<Status>(msg[sizeof o.run]);
  o.bytes = msg.substr(sizeof o.run + 1);
  return o;
}

// Rank 0: its own threads take runs from the coordinator directly; its main thread answers the
// other ranks until every one of their threads has retired.
std::vector<CaseResult> coordinate(Coordinator& c, unsigned jobs, std::size_t remote_threads) {
  std::vector<std::thread> threads;
  for (unsigned j = 0; j < jobs; ++j)
    threads.emplace_back([&] {
      for (std::int64_t k; (k = c.next()) >= 0;) c.take(run_one(c.cases(), c.controllers(), k), 0);
    });
  while (remote_threads > 0) {
    int waiting = 0;
    MPI_Iprobe(MPI_ANY_SOURCE, kRequest, MPI_COMM_WORLD, &waiting, MPI_STATUS_IGNORE);
    if (!waiting) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    int from = 0;
    const Outcome o = receive_outcome(from);
    c.take(o, from);
    const std::int64_t k = c.next();
    MPI_Send(&k, 1, MPI_INT64_T, from, kAssign, MPI_COMM_WORLD);
    if (k < 0) --remote_threads;
  }
  for (auto& t : threads) t.join();
  return c.finish();
}

// While a suite or a split run goes on: when a rank dies, mpirun ends the others with SIGTERM;
// rank 0 says so in one line (g_job_line), no temporary file is left (remove_temporary_files)
// and the rank exits 1. Async-signal-safe.
const char* g_job_line = "";
std::size_t g_job_line_size = 0;
extern "C" void on_job_ended(int) {
  remove_temporary_files();
  if (g_world.rank == 0) (void)!::write(STDERR_FILENO, g_job_line, g_job_line_size);
  std::_Exit(1);
}
const char kSuiteLine[] =
    "error: MPI: the job ended before the suite did (a rank died, or mpirun was stopped); nothing was written\n";
const char kRunLine[] =
    "error: MPI: the job ended before the run did (a rank died, or mpirun was stopped); the run directory has no "
    "run.json\n";

// The threads a rank takes by default: the machine's cores shared by its ranks, and no more than
// the cores it may run on (mpirun binds each rank to one core when it starts two or fewer)
unsigned default_jobs() {
  unsigned cores = std::max(1u, std::thread::hardware_concurrency() / static_cast<unsigned>(g_world.local_size));
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) cores = std::min(cores, static_cast<unsigned>(CPU_COUNT(&set)));
  return std::max(1u, cores);
}

}  // namespace

World start(int& argc, char**& argv) {
  if (!launched_by_mpi()) return g_world;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  g_world.mpi = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_world.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_world.size);
  MPI_Comm local;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, g_world.rank, MPI_INFO_NULL, &local);
  MPI_Comm_size(local, &g_world.local_size);
  MPI_Comm_free(&local);
  if (provided < MPI_THREAD_FUNNELED) throw IoError("MPI: the library gives no thread support (MPI_THREAD_FUNNELED)");
  check_same_build();
  return g_world;
}

const World& world() { return g_world; }

namespace {

// MPI's counts and displacements are ints: a message over 2 GiB to one rank is refused
int count_of(std::size_t bytes) {
  if (bytes > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw IoError("MPI: a message of " + std::to_string(bytes) + " bytes to one rank (at most 2 GiB)");
  return static_cast<int>(bytes);
}

// The strings of every rank's part laid end to end (displacements from counts).
std::vector<std::string> split_parts(const std::string& all, const std::vector<int>& counts) {
  std::vector<std::string> out(counts.size());
  std::size_t at = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    out[r] = all.substr(at, static_cast<std::size_t>(counts[r]));
    at += static_cast<std::size_t>(counts[r]);
  }
  return out;
}

std::vector<int> displacements(const std::vector<int>& counts) {
  std::vector<int> d(counts.size(), 0);
  for (std::size_t r = 1; r < counts.size(); ++r) d[r] = count_of(static_cast<std::size_t>(d[r - 1]) + counts[r - 1]);
  return d;
}

std::size_t total(const std::vector<int>& counts) {
  std::size_t n = 0;
  for (const int c : counts) n += static_cast<std::size_t>(c);
  return n;
}

// MPI_COMM_WORLD's collectives on strings of bytes: a count first, then the bytes
class MpiComm final : public split::Comm {
 public:
  int rank() const override { return g_world.rank; }
  int size() const override { return g_world.size; }
  std::vector<std::string> exchange(const std::vector<std::string>& to) override {
    const auto k = static_cast<std::size_t>(size());
    std::vector<int> send(k), recv(k);
    std::string out;
    for (std::size_t r = 0; r < k; ++r) send[r] = count_of(to[r].size()), out += to[r];
    MPI_Alltoall(send.data(), 1, MPI_INT, recv.data(), 1, MPI_INT, MPI_COMM_WORLD);
    std::string in(total(recv), '\0');
    MPI_Alltoallv(out.data(), send.data(), displacements(send).data(), MPI_BYTE, in.data(), recv.data(),
                  displacements(recv).data(), MPI_BYTE, MPI_COMM_WORLD);
    return split_parts(in, recv);
  }
  std::vector<std::string> allgather(const std::string& mine) override {
    int n = count_of(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(size()));
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    std::string all(total(counts), '\0');
    MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displacements(counts).data(), MPI_BYTE,
                   MPI_COMM_WORLD);
    return split_parts(all, counts);
  }
  // Point to point, in pieces of at most kPiece bytes: MPI's counts and displacements are int,
  // and what rank 0 gathers at the end of a split run (every agent's row of the summary, about
  // 90 bytes each) passes 2 GiB past some 2.4e7 agents. Each part lands in its own string.
  std::vector<std::string> gather(const std::string& mine) override {
    constexpr std::uint64_t kPiece = std::uint64_t{1} << 30;
    std::uint64_t n = mine.size();
    std::vector<std::uint64_t> sizes(rank() == 0 ? static_cast<std::size_t>(size()) : 0);
    MPI_Gather(&n, 1, MPI_UINT64_T, sizes.data(), 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    auto piece = [&](std::uint64_t at, std::uint64_t of) { return static_cast<int>(std::min(kPiece, of - at)); };
    if (rank() != 0) {
      for (std::uint64_t at = 0; at < n; at += kPiece)
        MPI_Send(mine.data() + at, piece(at, n), MPI_BYTE, 0, kGather, MPI_COMM_WORLD);
      return {};
    }
    std::vector<std::string> parts(sizes.size());
    parts[0] = mine;
    for (std::size_t r = 1; r < parts.size(); ++r) {
      parts[r].resize(sizes[r]);
      for (std::uint64_t at = 0; at < sizes[r]; at += kPiece)
        MPI_Recv(parts[r].data() + at, piece(at, sizes[r]), MPI_BYTE, static_cast<int>(r), kGather, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
    }
    return parts;
  }
};

}  // namespace

split::Comm& comm() {
  static MpiComm c;
  return c;
}

JobGuard::JobGuard() {
  if (!g_world.mpi || g_world.size < 2) return;
  g_job_line = kRunLine, g_job_line_size = sizeof kRunLine - 1;
  before_ = std::signal(SIGTERM, on_job_ended);
  installed_ = true;
}

JobGuard::~JobGuard() {
  if (installed_) std::signal(SIGTERM, before_);
}

void stop() {
  if (g_world.mpi) MPI_Finalize();
  g_world.mpi = false;
}

void abort_all(int code) {
  if (g_world.mpi) MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);
}

std::vector<CaseResult> run_suite(const std::vector<SuiteCase>& cases, const std::vector<std::string>& controllers,
                                  unsigned jobs,
                                  const std::function<void(std::size_t, std::size_t, const CaseResult&)>& progress) {
  if (jobs == 0) jobs = default_jobs();
  if (g_world.size == 1) return ftnav::run_suite(cases, controllers, jobs, progress);
  // on every rank: bad input fails on each before any message
  const std::vector<std::size_t> order = check_suite(cases, controllers);
  // how many threads each rank runs
  std::vector<unsigned> asked(static_cast<std::size_t>(g_world.size));
  MPI_Gather(&jobs, 1, MPI_UNSIGNED, asked.data(), 1, MPI_UNSIGNED, 0, MPI_COMM_WORLD);
  if (g_world.rank != 0) {
    serve(cases, controllers, jobs);
    return {};
  }
  std::size_t remote = 0;
  for (std::size_t r = 1; r < asked.size(); ++r) remote += asked[r];
  Coordinator c(cases, controllers, order, progress);
  g_job_line = kSuiteLine, g_job_line_size = sizeof kSuiteLine - 1;
  auto* const before = std::signal(SIGTERM, on_job_ended);
  auto results = coordinate(c, jobs, remote);
  std::signal(SIGTERM, before);
  return results;
}

}  // namespace ftnav::cluster
