#include "ftnav/run_writer.hpp"

#include <system_error>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {

RunWriter::RunWriter(Simulation& sim, std::filesystem::path dir, std::int64_t record_every, const std::string& format)
    : sim_(sim), dir_(std::move(dir)) {
  if (record_every < 0) throw InputError("RunWriter", "record_every", "must be >= 0");
  if (format != "csv" && format != "npy")
    throw InputError("RunWriter", "format", "\"" + format + "\" is not one of \"csv\", \"npy\"");
  if (dir_.empty()) throw InputError("RunWriter", "dir", "empty: give a directory");
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw IoError(dir_.string() + ": cannot create directory: " + ec.message());
  lock_ = std::make_unique<RunDirLock>(dir_);
  remove_manifest(dir_);  // before anything is written: the old manifest must not vouch for a mix
  write_json_file(dir_ / "scenario.json", to_json(sim.recorded_scenario()));
  if (record_every > 0) {
    const State& st = sim.state();
    recorder_ = make_file_recorder(format, dir_, sim.scenario(), sim.controller().uses_barrier(), "format",
                                   std::vector<std::uint64_t>(st.id.begin(), st.id.end()));
  }
  sim.set_recorder(recorder_.get(), record_every);
}

RunWriter::~RunWriter() {
  if (!closed_) sim_.set_recorder(nullptr);
}

void RunWriter::close() {
  if (closed_) return;
  closed_ = true;
  sim_.finish_recording();
  sim_.set_recorder(nullptr);
  if (recorder_) recorder_->finish();
  write_json_file(dir_ / "scenario.json", to_json(sim_.recorded_scenario()));
  write_json_file(dir_ / "summary.json", to_json(sim_.summary()));
  // last: run.json vouches for every file of this run, and only once all are in place
  std::vector<std::string> files = {"scenario.json"};
  if (recorder_) {
    const auto more = recorder_->files();
    files.insert(files.end(), more.begin(), more.end());
  }
  files.push_back("summary.json");
  write_manifest(dir_, files);
  lock_.reset();
}

}  // namespace ftnav
