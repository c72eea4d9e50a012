// A run directory as `ftnav run` writes it (docs/outputs.md), for a simulation driven by its
// caller: scenario.json (the scenario as made, with the events that happened: it runs again to
// the same bits), trajectory.csv or .npy and distances.csv (every record_every steps), and
// summary.json, then the manifest run.json (run_dir.hpp) last. It holds the directory's lock
// from construction to close(), so two writers never mix their files in one directory.
// `ftnav plot`, `view` and `verify` read it.
//
//   Simulation sim(scenario);
//   RunWriter out(sim, "out/mine");          // from the current state on
//   while (sim.step()) { ... sim.set_goal(...) ... }
//   out.close();                              // the final state, the summary, files in place
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "ftnav/output.hpp"
#include "ftnav/run_dir.hpp"
#include "ftnav/simulation.hpp"

namespace ftnav {

class RunWriter {
 public:
  /// Creates `dir`, takes its lock (RunDirLock: IoError naming the holder's pid when another
  /// run writes there), removes an old run's run.json and writes scenario.json; records the
  /// simulation's states from its current one on (record_every 0: no trajectory). format
  /// "csv" or "npy" (npy: a fixed set of agents). Throws InputError for a bad argument,
  /// IoError where the directory cannot be written. The simulation must outlive the writer,
  /// or close() be called first.
  RunWriter(Simulation& sim, std::filesystem::path dir, std::int64_t record_every = 1, const std::string& format = "csv");
  /// The same for a run whose states come from elsewhere (a run split across processes,
  /// whose rank 0 writes): the model's scenario (no events applied) and agents 0 .. N-1;
  /// recorder() takes the frames, close(summary) ends it.
  RunWriter(const Model& model, std::filesystem::path dir, std::int64_t record_every = 1,
            const std::string& format = "csv");
  /// Without close(): the trajectory's temporary files are removed, nothing is committed, no
  /// run.json is written (verify refuses the directory), the lock is released.
  ~RunWriter();
  RunWriter(const RunWriter&) = delete;
  RunWriter& operator=(const RunWriter&) = delete;

  /// Records the final state (if not yet), writes scenario.json (with every event applied)
  /// and summary.json, puts the trajectory files in place, writes run.json over them all and
  /// releases the lock. Once; later calls do nothing.
  void close();
  /// close() for a writer made from a model: `summary` is the run's.
  void close(const Summary& summary);
  /// The recorder of the frames (nullptr with record_every 0).
  Recorder* recorder() { return recorder_.get(); }
  const std::filesystem::path& dir() const { return dir_; }
  bool closed() const { return closed_; }
  /// Bytes of trajectory and distances written so far (0 with record_every 0).
  std::uint64_t bytes_written() { return recorder_ ? recorder_->bytes_written() : 0; }

 private:
  void open(const Scenario& scenario, bool has_barrier, std::vector<std::uint64_t> ids, std::int64_t record_every,
            const std::string& format);
  void commit(const Scenario& scenario, const Summary& summary);

  Simulation* sim_ = nullptr;     ///< the simulation recorded, if made from one
  const Model* model_ = nullptr;  ///< else the model
  std::filesystem::path dir_;
  std::unique_ptr<RunDirLock> lock_;  // before recorder_: released after its temporaries are gone
  std::unique_ptr<FileRecorder> recorder_;
  bool closed_ = false;
};

}  // namespace ftnav
