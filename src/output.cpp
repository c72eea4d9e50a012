#include "ftnav/output.hpp"

#include <unistd.h>

#include <atomic>
#include <bit>
#include <charconv>
#include <limits>
#include <stdexcept>
#include <cmath>
#include <system_error>

#include "ftnav/error.hpp"
#include "npy.hpp"
#include "temp_files.hpp"

namespace ftnav {

namespace fs = std::filesystem;

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)) {
  // unique to the process and the file: two runs into one directory (each refused by the
  // other's lock, RunDirLock) or two writers of one name never write into one temporary
  static std::atomic<unsigned long> counter{0};
  tmp_ = path_.parent_path() / ("." + path_.filename().string() + "." + std::to_string(::getpid()) + "." +
                                std::to_string(counter.fetch_add(1)) + ".tmp");
  slot_ = detail::register_temporary(tmp_.string());  // before the file exists: no window
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) {
    detail::unregister_temporary(slot_);
    throw IoError(tmp_.string() + ": cannot open for writing");
  }
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  out_.close();
  std::error_code ec;
  fs::remove(tmp_, ec);
  detail::unregister_temporary(slot_);
}

void AtomicFile::commit() {
  out_.flush();
  out_.close();
  if (!out_) throw IoError(tmp_.string() + ": write failed (disk full?)");
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) throw IoError(path_.string() + ": cannot rename into place: " + ec.message());
  committed_ = true;
  detail::unregister_temporary(slot_);
}

void AtomicFile::check() const {
  if (!out_) throw IoError(tmp_.string() + ": write failed (disk full?)");
}

std::uint64_t AtomicFile::written() {
  const auto at = out_.tellp();
  return at < 0 ? 0 : static_cast<std::uint64_t>(at);
}

void write_json_file(const fs::path& path, const nlohmann::ordered_json& doc) {
  AtomicFile f(path);
  f.stream() << doc.dump(2) << '\n';
  f.commit();
}

namespace {
// v.dump(2) written at nesting depth `depth`: its inner lines indented by depth levels more
// (a dump's only line breaks are its structure's: strings escape theirs)
void dump_at(std::ostream& out, const nlohmann::ordered_json& v, int depth) {
  const std::string text = v.dump(2);
  const std::string indent(static_cast<std::size_t>(2 * depth), ' ');
  std::size_t from = 0;
  for (std::size_t nl; (nl = text.find('\n', from)) != std::string::npos; from = nl + 1)
    out.write(text.data() + from, static_cast<std::streamsize>(nl + 1 - from)) << indent;
  out.write(text.data() + from, static_cast<std::streamsize>(text.size() - from));
}
}  // namespace

// nlohmann's dump(2) of an object: "{", then per member a line `  "key": value` (members
// separated by ","), then "}" on a line of its own; an empty array is "[]" and a non-empty
// one is its elements one level deeper, each on its own lines, in the same way.
void write_json_file(const fs::path& path, const nlohmann::ordered_json& doc,
                     const std::map<std::string, JsonArray>& arrays) {
  if (!doc.is_object()) throw std::logic_error("write_json_file: the document is not an object");
  AtomicFile f(path);
  std::ostream& out = f.stream();
  if (doc.empty()) {
    out << "{}\n";
  } else {
    out << '{';
    bool first = true;
    for (const auto& [key, value] : doc.items()) {
      out << (first ? "\n  " : ",\n  ") << nlohmann::ordered_json(key).dump() << ": ";
      first = false;
      const auto streamed = arrays.find(key);
      if (streamed == arrays.end()) {
        dump_at(out, value, 1);
        continue;
      }
      const JsonArray& a = streamed->second;
      if (a.size == 0) {
        out << "[]";
        continue;
      }
      out << '[';
      for (std::size_t i = 0; i < a.size; ++i) {
        out << (i ? ",\n    " : "\n    ");
        dump_at(out, a.element(i), 2);
      }
      out << "\n  ]";
    }
    out << "\n}\n";
  }
  f.commit();
}

std::string format_number(double x) {
  if (std::isnan(x)) return "";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

namespace {
// ",<x>" appended to a CSV line, without a temporary string
void append_field(std::string& line, double x) {
  char buf[33];
  buf[0] = ',';
  char* end = buf + 1;
  if (!std::isnan(x)) end = std::to_chars(buf + 1, buf + sizeof buf, x).ptr;
  line.append(buf, end);
}

// the agents of the first frame whose pairs get columns in distances.csv: at most 20
std::vector<std::uint64_t> pair_ids(const Scenario& s, std::vector<std::uint64_t> ids) {
  if (ids.empty())
    for (std::size_t i = 0; i < s.N(); ++i) ids.push_back(i);
  if (ids.size() > 20) ids.clear();
  return ids;
}

// distances.csv: the header, then one line per frame
void write_distances_header(std::ostream& out, const std::vector<std::uint64_t>& ids) {
  out << "t,min_distance";
  for (std::size_t a = 0; a < ids.size(); ++a)
    for (std::size_t b = a + 1; b < ids.size(); ++b) out << ",d_" << ids[a] << "_" << ids[b];
  out << '\n';
}

// a pair with an agent that is gone (removed) has empty fields
void write_distances_line(std::ostream& out, const Frame& f, const std::vector<std::uint64_t>& ids, std::string& line,
                          std::vector<std::size_t>& slot) {
  const std::size_t n = f.x.size() / static_cast<std::size_t>(f.scenario.dimension);
  const std::size_t dim = static_cast<std::size_t>(f.scenario.dimension);
  line = format_number(f.t);
  append_field(line, f.min_distance_now);
  const std::size_t pairs = ids.size();
  slot.assign(pairs, n);
  for (std::size_t a = 0, i = 0; a < pairs; ++a) {  // both ascend
    while (i < n && f.id[i] < ids[a]) ++i;
    if (i < n && f.id[i] == ids[a]) slot[a] = i;
  }
  for (std::size_t a = 0; a < pairs; ++a)
    for (std::size_t b = a + 1; b < pairs; ++b) {
      const std::size_t i = slot[a], j = slot[b];
      if (i == n || j == n) {
        line.push_back(',');
        continue;
      }
      double d2 = 0.0;
      for (std::size_t k = 0; k < dim; ++k) {
        const double d = f.x[i * dim + k] - f.x[j * dim + k];
        d2 += d * d;
      }
      append_field(line, std::sqrt(d2));
    }
  line.push_back('\n');
  out << line;
}

}  // namespace

CsvRecorder::CsvRecorder(const fs::path& dir, const Scenario& s, bool has_barrier, std::vector<std::uint64_t> ids)
    : trajectory_(dir / "trajectory.csv"),
      distances_(dir / "distances.csv"),
      has_barrier_(has_barrier),
      pair_ids_(pair_ids(s, std::move(ids))) {
  const char* axes[3] = {"x", "y", "z"};
  std::string h = "t,agent";
  for (int k = 0; k < s.dimension; ++k) h += std::string(",") + axes[k];
  for (int k = 0; k < s.dimension; ++k) h += std::string(",v") + axes[k];
  trajectory_.stream() << h << ",B\n";
  write_distances_header(distances_.stream(), pair_ids_);
}

void CsvRecorder::record(const Frame& f) {
  const std::size_t n = f.id.size(), dim = static_cast<std::size_t>(f.scenario.dimension);
  const std::string t = format_number(f.t);
  for (std::size_t i = 0; i < n; ++i) {
    line_ = t;
    line_.push_back(',');
    line_.append(std::to_string(f.id[i]));
    for (std::size_t k = 0; k < dim; ++k) append_field(line_, f.x[i * dim + k]);
    for (std::size_t k = 0; k < dim; ++k) append_field(line_, f.v[i * dim + k]);
    if (has_barrier_)
      append_field(line_, f.B[i]);
    else
      line_.push_back(',');
    line_.push_back('\n');
    trajectory_.stream() << line_;
  }
  write_distances_line(distances_.stream(), f, pair_ids_, line_, slot_);
  trajectory_.check();
  distances_.check();
}

void CsvRecorder::finish() {
  trajectory_.commit();
  distances_.commit();
}

std::string npy_header(const std::vector<std::int64_t>& shape) {
  // a Python tuple: (3,) or (3, 4, 5)
  std::string tuple;
  for (std::size_t k = 0; k < shape.size(); ++k) tuple += (k ? ", " : "") + std::to_string(shape[k]);
  if (shape.size() == 1) tuple += ",";
  std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (" + tuple + "), }";
  // magic, version 1.0, little-endian uint16 header length; the dict padded with spaces and
  // ended by a newline so that the data starts at byte 128 (NumPy asks for a multiple of 64)
  constexpr std::size_t kDataOffset = 128, kPrefix = 10;
  if (dict.size() + 1 > kDataOffset - kPrefix) throw std::invalid_argument("npy_header: shape too long");
  dict.append(kDataOffset - kPrefix - 1 - dict.size(), ' ');
  dict.push_back('\n');
  std::string h = "\x93NUMPY";
  h.push_back('\x01');
  h.push_back('\x00');
  const std::size_t len = dict.size();
  h.push_back(static_cast<char>(len & 0xff));
  h.push_back(static_cast<char>(len >> 8));
  return h + dict;
}

NpyRecorder::NpyRecorder(const fs::path& dir, const Scenario& s, bool has_barrier, std::vector<std::uint64_t> ids)
    : trajectory_(dir / "trajectory.npy"),
      times_(dir / "trajectory_t.npy"),
      distances_(dir / "distances.csv"),
      has_barrier_(has_barrier),
      pair_ids_(pair_ids(s, ids)),
      agents_(s.N()),
      columns_(2 * static_cast<std::size_t>(s.dimension) + 1) {
  static_assert(std::endian::native == std::endian::little, "NpyRecorder writes '<f8' as stored");
  // placeholders of the final headers (same length), rewritten by finish()
  trajectory_.stream() << npy_header({0, static_cast<std::int64_t>(agents_), static_cast<std::int64_t>(columns_)});
  times_.stream() << npy_header({0});
  write_distances_header(distances_.stream(), pair_ids_);
  buffer_.resize(agents_ * columns_);
}

void NpyRecorder::record(const Frame& f) {
  const std::size_t dim = static_cast<std::size_t>(f.scenario.dimension), c = columns_;
  // an (frames, N, columns) array holds one set of agents
  // (ids ascend and are never reused: any agent added changes the largest, one removed the count)
  if (frames_ == 0 && !f.id.empty()) last_id_ = f.id.back();
  if (f.id.size() != agents_ || (agents_ > 0 && f.id.back() != last_id_))
    throw IoError(trajectory_.path().string() + ": the agents changed during the run (added or removed); "
                  "trajectory.npy holds a fixed set: record with --format csv");
  // one row per agent: x (dim), v (dim), B (a plain copy, bound by memory: one thread)
  for (std::size_t i = 0; i < agents_; ++i) {
    double* row = &buffer_[i * c];
    for (std::size_t k = 0; k < dim; ++k) row[k] = f.x[i * dim + k];
    for (std::size_t k = 0; k < dim; ++k) row[dim + k] = f.v[i * dim + k];
    row[2 * dim] = has_barrier_ ? f.B[i] : std::numeric_limits<double>::quiet_NaN();
  }
  trajectory_.stream().write(reinterpret_cast<const char*>(buffer_.data()),
                             static_cast<std::streamsize>(buffer_.size() * sizeof(double)));
  times_.stream().write(reinterpret_cast<const char*>(&f.t), sizeof(double));
  write_distances_line(distances_.stream(), f, pair_ids_, line_, slot_);
  trajectory_.check();
  times_.check();
  distances_.check();
  ++frames_;
}

void NpyRecorder::finish() {
  trajectory_.stream().seekp(0);
  trajectory_.stream() << npy_header({frames_, static_cast<std::int64_t>(agents_), static_cast<std::int64_t>(columns_)});
  times_.stream().seekp(0);
  times_.stream() << npy_header({frames_});
  trajectory_.commit();
  times_.commit();
  distances_.commit();
}

std::unique_ptr<FileRecorder> make_file_recorder(const std::string& format, const fs::path& dir,
                                                 const Scenario& scenario, bool has_barrier,
                                                 const std::string& field, std::vector<std::uint64_t> ids) {
  if (format == "csv") return std::make_unique<CsvRecorder>(dir, scenario, has_barrier, std::move(ids));
  if (format == "npy") return std::make_unique<NpyRecorder>(dir, scenario, has_barrier, std::move(ids));
  throw InputError("command line", field, "\"" + format + "\" is not one of \"csv\", \"npy\"");
}

}  // namespace ftnav
