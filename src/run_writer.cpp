#include "ftnav/run_writer.hpp"

#include <system_error>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {

RunWriter::RunWriter(Simulation& sim, std::filesystem::path dir, std::int64_t record_every, const std::string& format)
    : sim_(&sim), dir_(std::move(dir)) {
  const State& st = sim.state();
  open(sim.recorded_scenario(), sim.controller().uses_barrier(), std::vector<std::uint64_t>(st.id.begin(), st.id.end()),
       record_every, format);
  sim.set_recorder(recorder_.get(), record_every);
}

RunWriter::RunWriter(const Model& model, std::filesystem::path dir, std::int64_t record_every, const std::string& format)
    : model_(&model), dir_(std::move(dir)) {
  std::vector<std::uint64_t> ids(model.scenario().N());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = i;
  open(model.scenario(), model.controller().uses_barrier(), std::move(ids), record_every, format);
}

void RunWriter::open(const Scenario& scenario, bool has_barrier, std::vector<std::uint64_t> ids,
                     std::int64_t record_every, const std::string& format) {
  if (record_every < 0) throw InputError("RunWriter", "record_every", "must be >= 0");
  if (format != "csv" && format != "npy")
    throw InputError("RunWriter", "format", "\"" + format + "\" is not one of \"csv\", \"npy\"");
  if (dir_.empty()) throw InputError("RunWriter", "dir", "empty: give a directory");
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw IoError(dir_.string() + ": cannot create directory: " + ec.message());
  lock_ = std::make_unique<RunDirLock>(dir_);
  remove_manifest(dir_);  // before anything is written: the old manifest must not vouch for a mix
  write_scenario_file(dir_ / "scenario.json", scenario);
  if (record_every > 0)
    recorder_ = make_file_recorder(format, dir_, scenario, has_barrier, "format", std::move(ids));
}

RunWriter::~RunWriter() {
  if (!closed_ && sim_) sim_->set_recorder(nullptr);
}

void RunWriter::close() {
  if (closed_) return;
  if (!sim_) throw InputError("RunWriter", "close", "a writer made from a model closes with the run's summary");
  closed_ = true;
  sim_->finish_recording();
  sim_->set_recorder(nullptr);
  commit(sim_->recorded_scenario(), sim_->summary());
}

void RunWriter::close(const Summary& summary) {
  if (closed_) return;
  closed_ = true;
  if (sim_)
    commit(sim_->recorded_scenario(), summary);
  else
    commit(model_->scenario(), summary);  // not through ?:, which would copy it
}

void RunWriter::commit(const Scenario& scenario, const Summary& summary) {
  if (recorder_) recorder_->finish();
  write_scenario_file(dir_ / "scenario.json", scenario);
  write_summary_file(dir_ / "summary.json", summary);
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
