#include "ftnav/run_dir.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <random>
#include <thread>

#include <nlohmann/json.hpp>

#include "ftnav/error.hpp"
#include "ftnav/output.hpp"
#include "sha256.hpp"
#include "temp_files.hpp"

namespace ftnav {

namespace fs = std::filesystem;

namespace {

// The pid the holder wrote into the lock file. It writes it just after taking the lock, so
// an empty file is read again for a moment before it is given up as unknown.
std::string holder_pid(int fd) {
  for (int attempt = 0; attempt < 20; ++attempt) {
    char buf[32] = {};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    if (n > 0) {
      std::string pid(buf, static_cast<std::size_t>(n));
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
      if (!pid.empty()) return pid;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return "unknown";
}

// Whether the open `fd` is still the file at `path`: the holder before us removes the lock
// file when it ends, so a file opened just before that removal is locked in vain.
bool still_at(int fd, const fs::path& path) {
  struct stat a {}, b {};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

std::string errno_text() { return std::strerror(errno); }

// a 128-bit random id: tells two runs of one directory apart (it is not in any data file)
std::string new_run_id() {
  std::random_device rd;
  std::mt19937_64 gen((std::uint64_t{rd()} << 32) ^ rd() ^
                      static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count()) ^
                      static_cast<std::uint64_t>(::getpid()));
  char buf[33];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(gen()),
                static_cast<unsigned long long>(gen()));
  return buf;
}

}  // namespace

RunDirLock::RunDirLock(const fs::path& dir) : path_(dir / kLockName) {
  for (int attempt = 0;; ++attempt) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw IoError(path_.string() + ": cannot open the lock file: " + errno_text());
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string pid = err == EWOULDBLOCK ? holder_pid(fd) : "";
      ::close(fd);
      if (err == EWOULDBLOCK)
        throw IoError(dir.string() + ": in use by another run (pid " + pid + "); wait for it to end or give another --out");
      throw IoError(path_.string() + ": cannot lock: " + std::strerror(err));
    }
    if (still_at(fd, path_)) {
      fd_ = fd;
      break;
    }
    ::close(fd);
    if (attempt == 100) throw IoError(path_.string() + ": cannot lock: the file keeps being replaced");
  }
  slot_ = detail::register_temporary(path_.string());
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const std::string why = errno_text();
    release();
    throw IoError(path_.string() + ": cannot write: " + why);
  }
}

void RunDirLock::release() noexcept {
  if (fd_ < 0) return;
  // removed while still held: a run that opened the file before cannot lock it until we close
  // it, and then finds it removed (still_at) and makes a new one
  ::unlink(path_.c_str());
  detail::unregister_temporary(slot_);
  ::close(fd_);
  fd_ = -1;
}

RunDirLock::~RunDirLock() { release(); }

void remove_manifest(const fs::path& dir) {
  std::error_code ec;
  fs::remove(dir / kManifestName, ec);
  if (ec) throw IoError((dir / kManifestName).string() + ": cannot remove the old run's manifest: " + ec.message());
}

void write_manifest(const fs::path& dir, const std::vector<std::string>& files) {
  nlohmann::ordered_json doc;
  doc["run_id"] = new_run_id();
  nlohmann::ordered_json list = nlohmann::ordered_json::object();
  for (const std::string& name : files) {
    std::uintmax_t bytes = 0;
    const std::string sha = sha256_file(dir / name, bytes);
    list[name] = {{"size", bytes}, {"sha256", sha}};
  }
  doc["files"] = std::move(list);
  write_json_file(dir / kManifestName, doc);
}

std::set<std::string> check_manifest(const fs::path& dir) {
  const fs::path path = dir / kManifestName;
  const std::string source = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(source, "", "missing: the run did not finish (killed or failed), or is not a run directory");
  nlohmann::json doc;
  try {
    std::ifstream in(path, std::ios::binary);
    doc = nlohmann::json::parse(in);
  } catch (const std::exception&) {
    throw InputError(source, "", "not a readable manifest (malformed JSON)");
  }
  if (!doc.is_object() || !doc.contains("files") || !doc["files"].is_object())
    throw InputError(source, "files", "missing or not an object");
  std::set<std::string> names;
  for (const auto& [name, entry] : doc["files"].items()) {
    if (!entry.is_object() || !entry.contains("size") || !entry["size"].is_number_unsigned() ||
        !entry.contains("sha256") || !entry["sha256"].is_string())
      throw InputError(source, "files." + name, "expected {\"size\": bytes, \"sha256\": hex}");
    const fs::path file = dir / name;
    if (name.find('/') != std::string::npos || !fs::is_regular_file(file, ec))
      throw InputError(file.string(), "", "listed in run.json but missing: the directory is not the run it records");
    std::uintmax_t bytes = 0;
    const std::string sha = sha256_file(file, bytes);
    if (bytes != entry["size"].get<std::uintmax_t>() || sha != entry["sha256"].get<std::string>())
      throw InputError(file.string(), "",
                       "does not match run.json (" + std::to_string(bytes) + " bytes, recorded " +
                           std::to_string(entry["size"].get<std::uintmax_t>()) +
                           "): changed after the run, or written by another run");
    names.insert(name);
  }
  return names;
}

}  // namespace ftnav
