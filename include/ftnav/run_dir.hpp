// The run directory as a whole (docs/outputs.md, "The run directory"): a lock, so that two runs
// never write one directory at once, and the manifest run.json, written last, so that a
// directory whose run did not finish, or whose files were mixed with another run's, is seen as
// such (`ftnav verify` refuses it).
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace ftnav {

/// The manifest's file name in a run directory.
inline constexpr const char* kManifestName = "run.json";
/// The lock file of a run directory, there while a run holds it.
inline constexpr const char* kLockName = ".ftnav.lock";

/// An exclusive lock on a run directory (which must exist): flock(2) on its `.ftnav.lock`,
/// which holds the holder's pid. Held until the object dies; the lock file is removed then.
class RunDirLock {
 public:
  /// Throws IoError `<dir>: in use by another run (pid P)` when another process, or another
  /// writer in this one, holds it, and IoError naming the lock file when it cannot be made.
  explicit RunDirLock(const std::filesystem::path& dir);
  ~RunDirLock();
  RunDirLock(const RunDirLock&) = delete;
  RunDirLock& operator=(const RunDirLock&) = delete;
  /// Removes the lock file and releases the lock (once; the destructor does it otherwise).
  void release() noexcept;

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  int slot_ = -1;  // the lock file among those remove_temporary_files() removes
};

/// Removes `dir`/run.json if there is one (a rerun does so before it writes anything, so that
/// the old manifest never vouches for a mix of old and new files). Throws IoError.
void remove_manifest(const std::filesystem::path& dir);

/// Writes `dir`/run.json atomically: a random run id and, for each of `files` (names in
/// `dir`), its size and SHA-256. Throws IoError.
void write_manifest(const std::filesystem::path& dir, const std::vector<std::string>& files);

/// Checks `dir` against its run.json: every file listed is there with its size and SHA-256.
/// Returns the names listed. Throws InputError naming run.json when it is missing or
/// malformed, or naming the first file that is missing or differs.
std::set<std::string> check_manifest(const std::filesystem::path& dir);

}  // namespace ftnav
