// Run outputs (docs/outputs.md): scenario.json, trajectory.csv (or trajectory.npy and
// trajectory_t.npy), distances.csv, summary.json.
// Every file is written to a temporary name in its directory and renamed when complete, so a
// reader never sees half a file. The temporary name is unique to the process and the file
// (`.<name>.<pid>.<n>.tmp`), so that two processes writing one name never share a temporary.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ftnav/simulation.hpp"

namespace ftnav {

/// A file that appears under its name only when commit() succeeds. Throws IoError on failure;
/// the temporary file is removed if the object dies uncommitted, or by remove_temporary_files().
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  const std::filesystem::path& path() const { return path_; }
  /// The temporary file it writes until commit().
  const std::filesystem::path& temporary_path() const { return tmp_; }
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  std::ostream& stream() { return out_; }
  void commit();
  /// Throws IoError ("write failed (disk full?)") if a write to the stream has failed: a
  /// recorder calls it after every frame, so a full disk stops a run at once, not at its end.
  void check() const;
  /// Bytes written to the stream so far (its position: buffered bytes count).
  std::uint64_t written();

 private:
  std::filesystem::path path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
  int slot_ = -1;  // its place among the files remove_temporary_files() removes
};

/// Removes every temporary file of an AtomicFile alive in this process, and the lock file of
/// every run directory it holds (RunDirLock, run_dir.hpp). Async-signal-safe: for a handler
/// that then ends the process at once (`ftnav run`'s second SIGINT).
void remove_temporary_files() noexcept;

/// Writes a JSON document atomically, indented, with a final newline.
void write_json_file(const std::filesystem::path& path, const nlohmann::ordered_json& doc);

/// A top-level array of a JSON document made one element at a time as it is written.
struct JsonArray {
  std::size_t size = 0;
  std::function<nlohmann::ordered_json(std::size_t)> element;  ///< element i, i < size
};

/// The same bytes as write_json_file(path, doc) of the whole document, where `doc` (an object)
/// holds each member named in `arrays` as a placeholder and the array is written in its place
/// one element at a time: a scenario or summary of 1e7 agents is never one document in memory.
void write_json_file(const std::filesystem::path& path, const nlohmann::ordered_json& doc,
                     const std::map<std::string, JsonArray>& arrays);

/// The shortest decimal form that reads back to the same double ("" for NaN).
std::string format_number(double x);

/// A recorder that streams files into a run directory; finish() puts them in place.
class FileRecorder : public Recorder {
 public:
  virtual void finish() = 0;
  /// The names of the files it writes into the run directory (for its manifest, run.json).
  virtual std::vector<std::string> files() const = 0;
  /// Bytes written into its files so far (a progress line shows it).
  virtual std::uint64_t bytes_written() = 0;
};

/// Streams trajectory.csv and distances.csv into a run directory while the run goes on;
/// finish() commits both.
class CsvRecorder final : public FileRecorder {
 public:
  /// `ids`: the agents of the first frame (empty: the scenario's, 0 .. N-1); with at most 20,
  /// distances.csv has a column for each pair of them (empty where one is gone).
  CsvRecorder(const std::filesystem::path& dir, const Scenario& scenario, bool has_barrier,
              std::vector<std::uint64_t> ids = {});
  void record(const Frame& frame) override;
  void finish() override;
  std::vector<std::string> files() const override { return {"trajectory.csv", "distances.csv"}; }
  std::uint64_t bytes_written() override { return trajectory_.written() + distances_.written(); }

 private:
  AtomicFile trajectory_, distances_;
  bool has_barrier_;
  std::vector<std::uint64_t> pair_ids_;  // distances.csv has one column per pair of these (N <= 20)
  std::string line_;
  std::vector<std::size_t> slot_;
};

/// Streams trajectory.npy (float64, shape (frames, N, 2 dim + 1): x, v, B per agent; B is NaN
/// without a barrier), trajectory_t.npy (float64, shape (frames,): t [s]) and distances.csv
/// (as CsvRecorder) into a run directory; finish() writes the final frame count into the two
/// NumPy headers and commits all three. A frame costs one buffered binary write of
/// N (2 dim + 1) doubles: no text formatting.
class NpyRecorder final : public FileRecorder {
 public:
  NpyRecorder(const std::filesystem::path& dir, const Scenario& scenario, bool has_barrier,
              std::vector<std::uint64_t> ids = {});
  void record(const Frame& frame) override;
  void finish() override;
  std::vector<std::string> files() const override { return {"trajectory.npy", "trajectory_t.npy", "distances.csv"}; }
  std::uint64_t bytes_written() override { return trajectory_.written() + times_.written() + distances_.written(); }

 private:
  AtomicFile trajectory_, times_, distances_;
  bool has_barrier_;
  std::vector<std::uint64_t> pair_ids_;
  std::size_t agents_, columns_;
  std::uint64_t last_id_ = 0;  ///< the largest id of the first frame
  std::vector<std::size_t> slot_;
  std::int64_t frames_ = 0;
  std::vector<double> buffer_;  ///< (N x columns) one frame
  std::string line_;
};

/// The recorder of `format`: "csv" (CsvRecorder) or "npy" (NpyRecorder). Throws InputError
/// naming `field` for any other format.
std::unique_ptr<FileRecorder> make_file_recorder(const std::string& format, const std::filesystem::path& dir,
                                                 const Scenario& scenario, bool has_barrier,
                                                 const std::string& field = "--format",
                                                 std::vector<std::uint64_t> ids = {});


}  // namespace ftnav
