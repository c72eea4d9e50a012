// One run split across processes (domain.hpp): the boxes, the agents' rows that travel between
// processes, and the step with its exchanges.
#include "domain.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <type_traits>

#include "ftnav/controller.hpp"
#include "ftnav/error.hpp"
#include "agent_arrays.hpp"
#include "model_edit.hpp"
#include "pack.hpp"
#include "renumber.hpp"
#include "parallel.hpp"
#include "step_stages.hpp"

namespace ftnav::split {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

bool Box::contains(const double* x, int dim) const {
  for (int k = 0; k < dim; ++k)
    if (!(x[k] >= lo[k] && x[k] < hi[k])) return false;
  return true;
}

double Box::distance(const double* x, int dim) const {
  double d2 = 0.0;
  for (int k = 0; k < dim; ++k) {
    const double out = x[k] < lo[k] ? lo[k] - x[k] : x[k] > hi[k] ? x[k] - hi[k] : 0.0;
    d2 += out * out;
  }
  return std::sqrt(d2);
}

double Box::depth(const double* x, int dim) const {
  double d = kInf;
  for (int k = 0; k < dim; ++k) d = std::min({d, x[k] - lo[k], hi[k] - x[k]});
  return std::max(d, 0.0);
}

namespace {

// the boxes of `parts` parts of the points `idx` (indices into x), within `box`, appended to out
void bisect_into(int dim, std::span<const double> x, std::vector<std::size_t>& idx, std::size_t begin,
                 std::size_t end, int parts, Box box, std::vector<Box>& out) {
  if (parts == 1 || end - begin < 2) {
    // fewer than two points for several parts: the first box holds them, the others the same
    // box and no agent (owner_of takes the first)
    for (int p = 0; p < parts; ++p) out.push_back(box);
    return;
  }
  const auto d = static_cast<std::size_t>(dim);
  // across the longest side of the points' bounding box (finite coordinates only)
  int axis = 0;
  double widest = -1.0;
  for (int k = 0; k < dim; ++k) {
    double lo = kInf, hi = -kInf;
    for (std::size_t q = begin; q < end; ++q) {
      const double c = x[idx[q] * d + static_cast<std::size_t>(k)];
      if (std::isfinite(c)) lo = std::min(lo, c), hi = std::max(hi, c);
    }
    if (hi - lo > widest) widest = hi - lo, axis = k;
  }
  const int left_parts = parts / 2;
  const std::size_t count = end - begin;
  const std::size_t cut = begin + count * static_cast<std::size_t>(left_parts) / static_cast<std::size_t>(parts);
  auto coord = [&](std::size_t i) { return x[i * d + static_cast<std::size_t>(axis)]; };
  std::nth_element(idx.begin() + static_cast<std::ptrdiff_t>(begin), idx.begin() + static_cast<std::ptrdiff_t>(cut),
                   idx.begin() + static_cast<std::ptrdiff_t>(end), [&](std::size_t a, std::size_t b) {
                     return coord(a) < coord(b) || (coord(a) == coord(b) && a < b);
                   });
  // the plane through the first point of the upper part; points on it belong above
  const double plane = coord(idx[cut]);
  Box lower = box, upper = box;
  lower.hi[axis] = plane;
  upper.lo[axis] = plane;
  const auto mid = std::partition(idx.begin() + static_cast<std::ptrdiff_t>(begin),
                                  idx.begin() + static_cast<std::ptrdiff_t>(end),
                                  [&](std::size_t i) { return coord(i) < plane; });
  const auto split = static_cast<std::size_t>(mid - idx.begin());
  bisect_into(dim, x, idx, begin, split, left_parts, lower, out);
  bisect_into(dim, x, idx, split, end, parts - left_parts, upper, out);
}

}  // namespace

std::vector<Box> bisect(int dim, std::span<const double> x, int parts) {
  Box all;
  for (int k = 0; k < 3; ++k) all.lo[k] = -kInf, all.hi[k] = kInf;
  std::vector<std::size_t> idx(x.size() / static_cast<std::size_t>(dim));
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  std::vector<Box> out;
  bisect_into(dim, x, idx, 0, idx.size(), std::max(parts, 1), all, out);
  return out;
}

int owner_of(std::span<const Box> boxes, const double* x, int dim) {
  for (std::size_t r = 0; r < boxes.size(); ++r)
    if (boxes[r].contains(x, dim)) return static_cast<int>(r);
  return 0;
}

std::string why_not_split(const Model& model) {
  const Scenario& s = model.scenario();
  const Controller& c = model.controller();
  if (!c.splits_across_ranks())
    return "controller " + std::string(c.name()) +
           " with neighbor_velocity simultaneous cannot run split across processes yet: it solves every agent "
           "in one serial order (docs/scale-out.md); its default (previous), and every other controller, can";
  if (s.integrator == "rk45") return "integrator rk45 cannot run split across processes yet (its stages evaluate the controller again); use euler";
  if (!s.events.empty()) return "a scenario with events cannot run split across processes yet";
  return {};
}

namespace {

using Clock = std::chrono::steady_clock;

// Every per-agent array of a State that travels with its agent: all but the neighbourhood's
// (found anew at every evaluation), the id and the position (a row's first fields).
template <class F>
void moved_arrays(State& st, std::size_t dim, F&& f) {
  for_each_agent_array(st, dim, [&](auto& v, std::size_t width) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    const void* p = &v;
    if constexpr (!std::is_same_v<T, ObstacleContact>)
      if (p != &st.id && p != &st.x && p != &st.neighborhood.nearest && p != &st.neighborhood.distance) f(v, width);
  });
}

// one row's place in the bytes received: where it starts and whose it is
struct RowRef {
  std::uint64_t id;
  std::string_view bytes;  ///< the row after its length
  int owner;               ///< the rank that owns the agent
  double x[3];             ///< its position [m]
};

// What the processes learn of each other after the control stage (one allgather).
struct Tally {
  double longest = 0.0;        ///< [m] the longest step dt ||v|| of an agent not arrived
  double min_now = kInf;       ///< [m] min pair distance at x
  std::uint64_t arrived = 0;   ///< agents owned and arrived
  std::uint64_t bad = std::numeric_limits<std::uint64_t>::max();  ///< lowest id of a non-finite velocity
  std::uint64_t owned = 0;     ///< agents owned (summed: N)
  std::uint64_t owned_most = 0;  ///< (over the processes: the most a process owns)
  std::uint8_t grew = 0;       ///< some B_i grew
  std::uint8_t interrupted = 0;
};

class SplitRun {
 public:
  SplitRun(const Model& world, Comm& comm, const SplitOptions& options)
      : world_(world), comm_(comm), opt_(options), K_(comm.size()), me_(comm.rank()),
        dim_(world.scenario().dimension), N_(world.scenario().N()), local_(world), ws_(world) {}

  Summary run(SplitStats* stats);

 private:
  const Scenario& world() const { return world_.scenario(); }
  std::size_t d() const { return static_cast<std::size_t>(dim_); }
  bool owned(std::size_t i) const { return owner_[i] == me_; }
  void start();
  void pack_row(ByteWriter& w, std::size_t i) const;
  double nearest_need() const;
  double chain_need() const;
  void rebuild(std::span<const std::size_t> keep, const std::vector<RowRef>& rows, std::size_t came);
  void sort_slots();
  /// appends the rows in `from` to `rows`: the processes' own agents, or ghosts of rank r = from's index
  void rows_of(const std::vector<std::string>& from, bool ghosts, std::vector<RowRef>& rows) const;
  void redistribute(bool migrate);
  void deepen(double need);
  bool imbalanced() const;
  void rebalance();
  void share_velocities();
  void evaluate();
  bool step();
  void index_shares();
  void record(std::int64_t& last, bool final);
  Summary finish();
  std::vector<std::string> exchange(std::vector<ByteWriter>&& out);
  template <class T>
  std::vector<T> allgather(const T& mine);

  const Model& world_;
  Comm& comm_;
  const SplitOptions& opt_;
  const int K_, me_, dim_;
  const std::size_t N_;
  std::vector<Box> boxes_;
  double reach_ = 0.0;   ///< [m] the largest safety distance of a pair
  double base_ = 0.0;    ///< [m] the least halo: reach_ and the controller's interaction range
  double halo_ = 0.0;    ///< [m] the halo depth w
  Model local_;          ///< this process's agents and ghosts, in an order of its own
  State st_;
  Workspace ws_;
  std::vector<int> owner_;  ///< (local N) each slot's owner rank
  std::size_t owned_count_ = 0;  ///< slots this process owns (owner_ == me_)
  std::vector<std::vector<std::size_t>> share_to_;    ///< per rank: owned slots that are its ghosts, by id
  std::vector<std::vector<std::size_t>> share_from_;  ///< per rank: ghost slots it owns, by id
  Tally tally_;             ///< of the state last evaluated, over every process
  std::int64_t barrier_increases_ = 0;
  SplitStats stats_;
  bool chains_ = false;     ///< the controller solves agents after their nearest (lbf)
  static constexpr std::int64_t kResortSteps = 64;
  std::int64_t sorted_at_ = -kResortSteps;  ///< the step of the last sort of the slots
  std::size_t came_since_sort_ = 0;          ///< agents that came from other processes since
};

template <class T>
std::vector<T> SplitRun::allgather(const T& mine) {
  static_assert(std::is_trivially_copyable_v<T>);
  const std::vector<std::string> all =
      comm_.allgather(std::string(reinterpret_cast<const char*>(&mine), sizeof(T)));
  std::vector<T> out(all.size());
  for (std::size_t r = 0; r < all.size(); ++r) {
    if (all[r].size() != sizeof(T)) throw IoError("split run: a message of the wrong size from rank " + std::to_string(r));
    std::memcpy(&out[r], all[r].data(), sizeof(T));
  }
  return out;
}

std::vector<std::string> SplitRun::exchange(std::vector<ByteWriter>&& out) {
  std::vector<std::string> to(out.size());
  for (std::size_t r = 0; r < out.size(); ++r) {
    to[r] = std::move(out[r].out);
    if (static_cast<int>(r) != me_) stats_.bytes_sent += to[r].size();
  }
  return comm_.exchange(to);
}

// A row: its length, id, then the model's rows (start, goal, radius, limit, waypoints, route,
// as the world has them), the state's (each with a byte saying whether the array is kept),
// x_k after an unchecked step (for the metrics within it), and the controller's memory.
void SplitRun::pack_row(ByteWriter& row, std::size_t i) const {
  const std::size_t at = row.out.size();
  row.scalar(std::uint32_t{0});  // the length, filled in below
  const Scenario& s = local_.scenario();
  const std::size_t dim = d();
  row.scalar(st_.id[i]);
  row.raw(&st_.x[i * dim], dim);
  row.raw(&s.start[i * dim], dim);
  row.raw(&s.goal[i * dim], dim);
  if (!world().radius.empty()) row.scalar(s.radius[i]);
  if (!world().max_speed.empty()) row.scalar(s.max_speed[i]);
  auto points = [&](const std::vector<std::uint32_t>& start, const std::vector<double>& data) {
    if (start.empty()) return;
    const std::uint32_t n = start[i + 1] - start[i];
    row.scalar(n);
    row.raw(data.data() + start[i] * dim, n * dim);
  };
  points(s.waypoint_start, s.waypoints);
  points(s.route_start, s.route);
  moved_arrays(const_cast<State&>(st_), dim, [&](auto& v, std::size_t width) {
    row.scalar(static_cast<std::uint8_t>(!v.empty()));
    if (!v.empty()) row.raw(&v[i * width], width);
  });
  const Workspace::Impl& wi = const_cast<Workspace&>(ws_).impl();
  row.scalar(static_cast<std::uint8_t>(wi.within_step));
  if (wi.within_step) row.raw(&wi.x_new[i * dim], dim);
  // a ghost's too: a ghost solved for a chain of nearest agents (lbf) reads it
  const std::string memory = st_.controller.get() ? st_.controller.get()->save_agent(i) : std::string();
  row.scalar(static_cast<std::uint32_t>(memory.size()));
  row.out.append(memory);
  const auto length = static_cast<std::uint32_t>(row.out.size() - at - sizeof(std::uint32_t));
  std::memcpy(row.out.data() + at, &length, sizeof length);
}

// the rows in `from` (each a length and its bytes)
std::size_t count_rows(const std::vector<std::string>& from) {
  std::size_t n = 0;
  for (const std::string& part : from) {
    ByteReader in{part, "split run: agent rows"};
    while (!in.in.empty()) {
      const auto len = in.get<std::uint32_t>();
      if (len > in.in.size()) throw IoError("split run: a truncated agent row");
      in.in.remove_prefix(len);
      ++n;
    }
  }
  return n;
}

void SplitRun::rows_of(const std::vector<std::string>& from, bool ghosts, std::vector<RowRef>& rows) const {
  for (std::size_t r = 0; r < from.size(); ++r) {
    ByteReader in{from[r], "split run: agent rows"};
    while (!in.in.empty()) {
      const auto len = in.get<std::uint32_t>();
      if (len < sizeof(std::uint64_t) || len > in.in.size()) throw IoError("split run: a truncated agent row from rank " + std::to_string(r));
      const std::string_view bytes = in.in.substr(0, len);
      RowRef row{0, bytes, ghosts ? static_cast<int>(r) : me_, {0.0, 0.0, 0.0}};
      ByteReader head{bytes, "split run: agent row"};
      row.id = head.get<std::uint64_t>();
      head.raw(row.x, d());
      rows.push_back(row);
      in.in.remove_prefix(len);
    }
  }
}

// The local model and state after a redistribution: the owned agents that stay keep all they
// hold where they are (moved down to slots 0 .. keep.size() - 1), the rows (agents that came,
// then ghosts) are appended, each in the order pack_row wrote it, and the neighbourhood is left
// to the next evaluation. Every scalar of the run's record stays.
void SplitRun::rebuild(std::span<const std::size_t> keep, const std::vector<RowRef>& rows, std::size_t came) {
  const std::size_t dim = d(), kept = keep.size(), n = kept + rows.size();
  Scenario& s = ModelEdit::scenario(local_);
  Workspace::Impl& wi = ws_.impl();
  permute_scenario(s, keep);  // keep ascending: in place
  for_each_agent_array(st_, dim, [&](auto& v, std::size_t width) { permute_rows(v, keep, width); });
  if (wi.within_step) permute_rows(wi.x_new, keep, dim); else wi.x_new.clear();
  permute_rows(owner_, keep, 1);

  // an array of `width` values a row: room for every row at once
  auto append = [&](ByteReader& in, auto& v, std::size_t width) {
    if (v.capacity() < n * width) v.reserve(n * width);
    v.resize(v.size() + width);
    in.raw(v.data() + v.size() - width, width);
  };
  std::vector<std::string_view> memory(rows.size());
  for (std::size_t q = 0; q < rows.size(); ++q) {
    ByteReader in{rows[q].bytes, "split run: agent row"};
    st_.id.push_back(in.get<std::uint64_t>());
    owner_.push_back(rows[q].owner);
    append(in, st_.x, dim);
    append(in, s.start, dim);
    append(in, s.goal, dim);
    if (!world().radius.empty()) append(in, s.radius, 1);
    if (!world().max_speed.empty()) append(in, s.max_speed, 1);
    auto points = [&](std::vector<std::uint32_t>& start, std::vector<double>& data) {
      if (start.empty()) return;
      const auto count = in.get<std::uint32_t>();
      data.resize(data.size() + std::size_t{count} * dim);
      in.raw(data.data() + data.size() - std::size_t{count} * dim, std::size_t{count} * dim);
      start.push_back(start.back() + count);
    };
    points(s.waypoint_start, s.waypoints);
    points(s.route_start, s.route);
    moved_arrays(st_, dim, [&](auto& v, std::size_t width) {
      if (in.get<std::uint8_t>()) append(in, v, width);
    });
    if (in.get<std::uint8_t>()) append(in, wi.x_new, dim);
    const auto bytes = in.get<std::uint32_t>();
    if (bytes > in.in.size()) throw IoError("split run: an agent row's memory past its end");
    memory[q] = in.in.substr(0, bytes);
  }
  // an array some rows had and others not (or the agents that stayed): rows of another build
  moved_arrays(st_, dim, [&](auto& v, std::size_t width) {
    if (!v.empty() && v.size() != n * width) throw IoError("split run: agent rows that do not hold the same arrays");
  });
  ModelEdit::agents_changed(local_);
  // the controller's memory: the stayers' where it was, the rows' loaded
  if (st_.controller.get()) {
    std::vector<std::size_t> old_slot(keep.begin(), keep.end());
    old_slot.resize(n, kNoAgent);
    st_.controller.get()->remap_agents(old_slot);
  } else {
    st_.controller = local_.controller().make_workspace(local_.scenario());
  }
  for (std::size_t q = 0; q < rows.size(); ++q)
    if (!memory[q].empty() && st_.controller.get()) st_.controller.get()->load_agent(kept + q, memory[q]);
  st_.neighborhood.nearest.assign(n, 0);
  st_.neighborhood.distance.assign(n, 0.0);
  if (!local_.obstacles().empty()) st_.neighborhood.obstacle.assign(n, ObstacleContact{});
  else st_.neighborhood.obstacle.clear();
  if (st_.velocity.size() != n * dim) st_.velocity.assign(n * dim, 0.0);
  st_.arrived_count = static_cast<std::size_t>(std::count(st_.arrived.begin(), st_.arrived.end(), std::uint8_t{1}));
  // sorted again when the slots out of order (agents that came since the last sort, and the
  // ghosts) pass an eighth, or every kResortSteps steps as the agents move
  came_since_sort_ += came;
  if (8 * (came_since_sort_ + rows.size() - came) > n || st_.steps - sorted_at_ >= kResortSteps) sort_slots();
  wi.indexed = nullptr;
  wi.step_check.largest_excess.reset();  // of these agents
  index_shares();
}

// Slots along a Morton curve of the positions (results do not depend on the slots,
// src/renumber.hpp; the step's loops run faster on agents near in memory).
void SplitRun::sort_slots() {
  const std::size_t dim = d();
  const std::vector<std::size_t> order = morton_order(dim_, st_.x, st_.id);
  Workspace::Impl& wi = ws_.impl();
  permute_rows(wi.x_new, order, dim);
  permute_rows(owner_, order, 1);
  permute_agents(local_, st_, ws_, order);
  sorted_at_ = st_.steps;
  came_since_sort_ = 0;
}

// After a commit (migrate): every agent that left its box goes to the process whose box holds
// it, with its memory; then every process sends the rows of its agents near another's box on
// as ghosts. Without migrate (a deeper halo at the same state) only the ghosts are sent anew.
// The agents that stay are not packed: they stay in their slots.
void SplitRun::redistribute(bool migrate) {
  const std::size_t dim = d();
  std::vector<ByteWriter> moving(static_cast<std::size_t>(K_));
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < st_.id.size(); ++i) {
    if (!owned(i)) continue;
    const int to = migrate ? owner_of(boxes_, &st_.x[i * dim], dim_) : me_;
    if (to == me_) keep.push_back(i);
    else pack_row(moving[static_cast<std::size_t>(to)], i);
  }
  const std::vector<std::string> arrived = migrate ? exchange(std::move(moving)) : std::vector<std::string>{};
  std::vector<RowRef> rows;
  rows_of(arrived, false, rows);
  std::vector<ByteWriter> out(static_cast<std::size_t>(K_));
  auto near = [&](int r, const double* x) { return r != me_ && boxes_[static_cast<std::size_t>(r)].distance(x, dim_) <= halo_; };
  for (const std::size_t i : keep)
    for (int r = 0; r < K_; ++r)
      if (near(r, &st_.x[i * dim])) pack_row(out[static_cast<std::size_t>(r)], i);
  for (const RowRef& row : rows)
    for (int r = 0; r < K_; ++r)
      if (near(r, row.x)) {
        ByteWriter& w = out[static_cast<std::size_t>(r)];
        w.scalar(static_cast<std::uint32_t>(row.bytes.size()));
        w.out.append(row.bytes);
      }
  const std::vector<std::string> from = exchange(std::move(out));
  const std::size_t owned_now = keep.size() + rows.size();
  const std::size_t came = rows.size();
  rows.reserve(came + count_rows(from));
  rows_of(from, true, rows);
  rebuild(keep, rows, came);
  owned_count_ = owned_now;
  stats_.owned_max = std::max(stats_.owned_max, owned_now);
  stats_.ghosts_max = std::max(stats_.ghosts_max, owner_.size() - owned_now);
}

// The boxes are cut again when the busiest process owns more than opt_.rebalance times its
// share (rounded up: a few agents over many processes are not imbalanced).
bool SplitRun::imbalanced() const {
  if (!(opt_.rebalance > 0.0) || K_ == 1) return false;
  const double share = std::ceil(static_cast<double>(tally_.owned) / K_);
  return static_cast<double>(tally_.owned_most) > opt_.rebalance * share;
}

// Boxes of equal counts again, by the same bisection as at the start, of the agents' positions
// now: each process's owned agents at an even stride, at most kSample in all. The redistribute
// that follows moves each agent to its new owner. The boxes decide only which process steps an
// agent, never its result.
void SplitRun::rebalance() {
  constexpr std::uint64_t kSample = std::uint64_t{1} << 20;
  const std::uint64_t stride = std::max<std::uint64_t>(1, (tally_.owned + kSample - 1) / kSample);
  const std::size_t dim = d();
  ByteWriter w;
  std::uint64_t q = 0;
  for (std::size_t i = 0; i < st_.id.size(); ++i)
    if (owned(i) && q++ % stride == 0) w.raw(&st_.x[i * dim], dim);
  std::vector<double> x;
  for (const std::string& part : comm_.allgather(w.out)) {
    if (part.empty()) continue;  // a process that owns no agent
    const std::size_t at = x.size();
    x.resize(at + part.size() / sizeof(double));
    std::memcpy(x.data() + at, part.data(), part.size() / sizeof(double) * sizeof(double));
  }
  boxes_ = bisect(dim_, x, K_);
  ++stats_.rebalanced;
}

void SplitRun::deepen(double need) {
  halo_ = std::isfinite(need) ? std::max(halo_, 1.25 * need) : kInf;
  ++stats_.deepened;
  redistribute(false);
}

void SplitRun::share_velocities() {
  const std::size_t dim = d();
  std::vector<ByteWriter> out(static_cast<std::size_t>(K_));
  for (int r = 0; r < K_; ++r)
    for (const std::size_t i : share_to_[static_cast<std::size_t>(r)]) out[static_cast<std::size_t>(r)].raw(&st_.velocity[i * dim], dim);
  const std::vector<std::string> from = exchange(std::move(out));
  for (int r = 0; r < K_; ++r) {
    const auto& slots = share_from_[static_cast<std::size_t>(r)];
    ByteReader in{from[static_cast<std::size_t>(r)], "split run: ghost velocities"};
    for (const std::size_t g : slots) in.raw(&st_.velocity[g * dim], dim);
    if (!in.in.empty()) throw IoError("split run: rank " + std::to_string(r) + " sent velocities for other ghosts");
  }
}

// The halo this process needs at the state sensed: agent i's nearest is exact if the ball of
// its distance (and the radius spread, for its pair of least clearance) lies within the box
// grown by the halo, i.e. distance + spread - depth_i <= w.
double SplitRun::nearest_need() const {
  const double spread = world_.radius_spread();
  const Box& box = boxes_[static_cast<std::size_t>(me_)];
  double need = 0.0;
  for (std::size_t i = 0; i < st_.id.size(); ++i)
    if (owned(i)) need = std::max(need, st_.neighborhood.distance[i] + spread - box.depth(&st_.x[i * d()], dim_));
  return need;
}

// The same for a controller that solves an agent after its nearest (lbf): every agent of an
// owned agent's chain of nearest agents is solved here, so each must have its nearest and its
// neighbours within the halo: a ghost j at distance b_j from the box needs
// b_j + max(neighbour range, its nearest's distance + spread). The chain is walked once per
// agent (need_of keeps each agent's answer); a mutual pair ends it.
double SplitRun::chain_need() const {
  const Scenario& s = local_.scenario();
  const std::size_t n = st_.id.size();
  const double spread = world_.radius_spread();
  const Box& box = boxes_[static_cast<std::size_t>(me_)];
  auto own = [&](std::size_t j) {
    const double dj = st_.neighborhood.distance[j] + spread;
    return owned(j) ? dj - box.depth(&st_.x[j * d()], dim_) : box.distance(&st_.x[j * d()], dim_) + std::max(base_, dj);
  };
  auto next = [&](std::size_t j) {  // the agent j is solved after, n if none
    const std::size_t k = barrier_neighbor(s, st_, st_.neighborhood, j).j;
    return k < n && !st_.arrived[k] ? k : n;
  };
  constexpr double kUnknown = -kInf;
  std::vector<double> need_of(n, kUnknown);
  std::vector<std::size_t> path;
  std::vector<std::uint8_t> on_path(n, 0);
  double most = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!owned(i) || st_.arrived[i]) continue;
    path.clear();
    std::size_t j = i;
    while (j < n && need_of[j] == kUnknown && !on_path[j]) {
      on_path[j] = 1;
      path.push_back(j);
      j = next(j);
    }
    double running = j < n && need_of[j] != kUnknown ? need_of[j] : 0.0;
    if (j < n && on_path[j])  // a cycle (a mutual pair): each of its agents needs all of it
      for (auto it = std::find(path.begin(), path.end(), j); it != path.end(); ++it) running = std::max(running, own(*it));
    for (auto it = path.rbegin(); it != path.rend(); ++it) {
      running = std::max(running, own(*it));
      need_of[*it] = running;
      on_path[*it] = 0;
    }
    most = std::max(most, need_of[i]);
  }
  return most;
}

// The state at x evaluated as one process would (sense, control), the ghosts' velocities from
// their owners, and what the stop checks need from every process. The halo is deepened (and
// the state evaluated again, its counters as before) where an agent's nearest could lie beyond
// the ghosts or the next step could bring an agent closer than the halo covers.
void SplitRun::evaluate() {
  Workspace::Impl& wi = ws_.impl();
  const Scenario& s = local_.scenario();
  const std::size_t dim = d();
  for (;;) {
    // what sense and control change beside what they compute anew, to evaluate again
    struct Before {
      RunCounters counters;
      ControlStats control;
      double min_distance, min_clearance;
      WorkspacePtr controller;  // a copy of the controller's memory
      bool within_step;
    } const before{st_.counters, st_.control, st_.min_distance, st_.min_clearance, st_.controller, wi.within_step};
    auto restore = [&] {
      st_.counters = before.counters, st_.control = before.control;
      st_.min_distance = before.min_distance, st_.min_clearance = before.min_clearance;
      st_.controller = before.controller;
      wi.within_step = before.within_step;
    };
    sense(local_, st_, wi);
    const double need = st_.id.size() == N_ ? 0.0 : chains_ ? chain_need() : nearest_need();
    double most = 0.0;
    for (const double v : allgather(need)) most = std::max(most, v);
    if (most > halo_) {
      restore();
      deepen(most);
      continue;
    }
    control(local_, st_, wi);
    share_velocities();
    Tally mine;
    mine.min_now = st_.min_distance_now;  // sense's, over this process's agents
    for (std::size_t i = 0; i < st_.id.size(); ++i) {
      if (!owned(i)) continue;
      if (st_.arrived[i]) {
        ++mine.arrived;
        continue;
      }
      double v2 = 0.0;
      for (std::size_t k = 0; k < dim; ++k) v2 += st_.velocity[i * dim + k] * st_.velocity[i * dim + k];
      if (std::isfinite(v2)) mine.longest = std::max(mine.longest, s.params.dt * std::sqrt(v2));
    }
    const std::size_t bad = first_non_finite_velocity(s, st_, wi);
    if (bad < st_.id.size()) mine.bad = st_.id[bad];
    mine.owned = mine.owned_most = owned_count_;
    mine.grew = wi.barrier_grew;
    mine.interrupted = opt_.interrupt && opt_.interrupt->load(std::memory_order_relaxed);
    Tally all;
    for (const Tally& t : allgather(mine)) {
      all.longest = std::max(all.longest, t.longest), all.min_now = std::min(all.min_now, t.min_now);
      all.arrived += t.arrived, all.bad = std::min(all.bad, t.bad);
      all.owned += t.owned, all.owned_most = std::max(all.owned_most, t.owned_most);
      all.grew |= t.grew, all.interrupted |= t.interrupted;
    }
    // the next step's pairs (certified) and the metrics within it (not) reach reach_ + 2 L
    const double step_need = reach_ + 2.0 * all.longest;
    if (step_need > halo_) {  // every process alike: the tally is everyone's
      restore();
      deepen(step_need);
      continue;
    }
    tally_ = all;
    break;
  }
  st_.min_distance_now = tally_.min_now;
  if (tally_.grew) ++barrier_increases_;
  // the stop checks, in decide()'s order
  if (tally_.arrived == N_) return stop(st_, "all arrived");
  if (tally_.bad != std::numeric_limits<std::uint64_t>::max()) {
    std::string detail;
    for (std::size_t i = 0; i < st_.id.size(); ++i)
      if (owned(i) && st_.id[i] == tally_.bad) detail = non_finite_velocity_detail(s, st_, i);
    for (const std::string& d : comm_.allgather(detail))
      if (!d.empty()) st_.stop_detail = d;
    return stop(st_, "diverged");
  }
  if (reached_t_end(local_, st_)) return stop(st_, "t_end");
}

// One step of every process together: propose, certify (a step rejected anywhere is halved
// everywhere), commit, move the agents, evaluate. False once the run stopped in it.
bool SplitRun::step() {
  Workspace::Impl& wi = ws_.impl();
  const Scenario& s = local_.scenario();
  const Params& p = s.params;
  ensure_indexed(s, st_, wi);
  // what a trial step found, for the message of a step that cannot be certified
  struct Found {
    std::uint8_t pair = 0, obstacle = 0, diverged = 0;
    std::uint64_t pair_i = 0, pair_j = 0, obstacle_i = 0, obstacle_part = 0, diverged_id = 0;
    double pair_distance = 0.0, obstacle_distance = 0.0;
  };
  double h = p.dt;
  for (;;) {
    Found mine;
    if (!propose(local_, st_, wi, h)) mine.diverged = 1, mine.diverged_id = st_.id[wi.diverged];
    const std::string detail = mine.diverged ? st_.stop_detail : std::string();
    PairViolation bp, bo;
    if (!mine.diverged && local_.certified()) {
      mine.pair = find_step_violation(s, wi.grid, st_.x, wi.x_new, bp, wi.step_check, st_.neighborhood.distance, st_.id);
      mine.obstacle = find_obstacle_violation(s, local_.obstacles(), st_.x, wi.x_new, bo, wi.step_check, st_.id);
      if (mine.pair)
        mine.pair_i = st_.id[bp.i], mine.pair_j = bp.j < s.N() ? st_.id[bp.j] : N_ + (bp.j - s.N()),
        mine.pair_distance = bp.distance;
      if (mine.obstacle) mine.obstacle_i = st_.id[bo.i], mine.obstacle_part = bo.j, mine.obstacle_distance = bo.distance;
    }
    const std::vector<Found> all = allgather(mine);
    // divergence: the lowest id's message (the process that found it says it)
    std::optional<std::size_t> first;
    for (std::size_t r = 0; r < all.size(); ++r)
      if (all[r].diverged && (!first || all[r].diverged_id < all[*first].diverged_id)) first = r;
    if (first) {
      st_.stop_detail = comm_.allgather(detail)[*first];
      stop(st_, "diverged");
      return false;
    }
    std::optional<Found> first_pair, first_obstacle;
    for (const Found& f : all) {
      if (f.pair && (!first_pair || std::pair(f.pair_i, f.pair_j) < std::pair(first_pair->pair_i, first_pair->pair_j)))
        first_pair = f;
      if (f.obstacle && (!first_obstacle || f.obstacle_i < first_obstacle->obstacle_i)) first_obstacle = f;
    }
    if (!first_pair && !first_obstacle) break;
    ++st_.counters.rejected_steps;
    h *= 0.5;
    if (h < p.dt * kMinStepFraction) {
      PairViolation bad;
      if (first_pair) {
        bad.distance = first_pair->pair_distance;
        st_.stop_detail = uncertifiable_detail(local_, bad, first_pair->pair_i, first_pair->pair_j, h, st_.t);
      } else {
        bad.obstacle = true, bad.distance = first_obstacle->obstacle_distance;
        st_.stop_detail =
            uncertifiable_detail(local_, bad, first_obstacle->obstacle_i, first_obstacle->obstacle_part, h, st_.t);
      }
      stop(st_, "uncertifiable step");
      return false;
    }
  }
  commit(local_, st_, wi, h);
  if (imbalanced()) rebalance();
  redistribute(true);
  evaluate();
  return true;
}


// The boxes from the starts, the halo from the controller and the limits, and this process's
// agents and ghosts made from the model as one process makes them (init), then evaluated.
void SplitRun::start() {
  const Scenario& w = world();
  const std::size_t dim = d();
  boxes_ = bisect(dim_, w.start, K_);
  reach_ = w.params.d_c + 2.0 * world_.largest_excess();
  const double range = world_.controller().interaction_range(w);
  base_ = std::max(reach_, std::isfinite(range) ? range : world_.controller().neighbour_range(w));
  chains_ = world_.controller().solves_after_nearest();
  // the longest step the limits allow, when every agent has one (else the first evaluation finds it)
  double v_max = 0.0;
  bool limited = true;
  for (std::size_t i = 0; i < N_; ++i) {
    const double l = w.speed_limit(i, 0.0);
    limited = limited && l > 0.0 && std::isfinite(l);
    v_max = std::max(v_max, l);
  }
  halo_ = 1.25 * (base_ + (limited ? 2.0 * v_max * w.params.dt : 0.0));

  // the world's rows of this process's agents, then ghosts, by id
  std::vector<std::size_t> ids;
  std::vector<int> owners;
  const Box& mine = boxes_[static_cast<std::size_t>(me_)];
  for (std::size_t i = 0; i < N_; ++i) {
    const double* x = &w.start[i * dim];
    const int o = owner_of(boxes_, x, dim_);
    if (o == me_ || mine.distance(x, dim_) <= halo_) ids.push_back(i), owners.push_back(o);
  }
  Scenario& s = ModelEdit::scenario(local_);
  s = w;
  permute_scenario(s, ids);
  ModelEdit::agents_changed(local_);
  init_unevaluated(local_, st_);
  for (std::size_t q = 0; q < ids.size(); ++q) st_.id[q] = ids[q];
  st_.next_id = N_;
  Workspace::Impl& wi = ws_.impl();
  wi.threads = std::max(opt_.threads, 1);
  owner_ = owners;
  owned_count_ = static_cast<std::size_t>(std::count(owner_.begin(), owner_.end(), me_));
  index_shares();
  evaluate();
}

// which owned slots' velocities go to which process after each control stage, and which
// ghost slots take them: both ends list them by id (the slots are in their own order)
void SplitRun::index_shares() {
  const std::size_t n = owner_.size(), dim = d();
  Workspace::Impl& wi = ws_.impl();
  wi.ghost.resize(n);
  share_to_.assign(static_cast<std::size_t>(K_), {});
  share_from_.assign(static_cast<std::size_t>(K_), {});
  for (std::size_t q = 0; q < n; ++q) {
    wi.ghost[q] = !owned(q);
    if (!owned(q)) {
      share_from_[static_cast<std::size_t>(owner_[q])].push_back(q);
      continue;
    }
    for (int r = 0; r < K_; ++r)
      if (r != me_ && boxes_[static_cast<std::size_t>(r)].distance(&st_.x[q * dim], dim_) <= halo_)
        share_to_[static_cast<std::size_t>(r)].push_back(q);
  }
  auto by_id = [&](std::size_t a, std::size_t b) { return st_.id[a] < st_.id[b]; };
  for (auto* lists : {&share_to_, &share_from_})
    for (auto& l : *lists) std::sort(l.begin(), l.end(), by_id);
}

// The frame of the state at rank 0, in id order, for its recorder (if due).
void SplitRun::record(std::int64_t& last, bool final) {
  if (opt_.record_every <= 0 || last == st_.steps || (!final && st_.steps % opt_.record_every != 0)) return;
  last = st_.steps;
  const std::size_t dim = d();
  const bool barrier = world_.controller().uses_barrier();  // the model's: a process may hold no agent
  ByteWriter w;
  for (std::size_t i = 0; i < st_.id.size(); ++i) {
    if (!owned(i)) continue;
    w.scalar(st_.id[i]);
    w.raw(&st_.x[i * dim], dim);
    w.raw(&st_.velocity[i * dim], dim);
    if (barrier) w.scalar(st_.barrier[i]);
  }
  const std::vector<std::string> parts = comm_.gather(w.out);
  if (me_ != 0 || !opt_.recorder) return;
  std::vector<double> x(N_ * dim), v(N_ * dim), B(barrier ? N_ : 0);
  std::vector<std::uint64_t> id(N_);
  std::iota(id.begin(), id.end(), std::uint64_t{0});
  for (const std::string& part : parts) {
    ByteReader in{part, "split run: a frame"};
    while (!in.in.empty()) {
      const auto i = in.get<std::uint64_t>();
      if (i >= N_) throw IoError("split run: a frame names agent " + std::to_string(i));
      in.raw(&x[i * dim], dim);
      in.raw(&v[i * dim], dim);
      if (barrier) in.raw(&B[i], 1);
    }
  }
  opt_.recorder->record(Frame{world(), st_.t, st_.steps, x, v, B, id, st_.min_distance_now});
}

// Every process's part of the summary, joined at rank 0 as one process would give it.
Summary SplitRun::finish() {
  Summary part = summarize(local_, st_);  // per_agent by id
  std::vector<std::uint64_t> mine;
  for (std::size_t i = 0; i < st_.id.size(); ++i)
    if (owned(i)) mine.push_back(st_.id[i]);
  std::sort(mine.begin(), mine.end());
  std::erase_if(part.per_agent,
                [&](const AgentOutcome& a) { return !std::binary_search(mine.begin(), mine.end(), a.id); });
  st_ = State{};  // the run is over: room for the whole run's per-agent rows at rank 0
  std::string packed = pack(part);
  if (me_ == 0) std::vector<AgentOutcome>().swap(part.per_agent);  // they are in the bytes too
  std::vector<std::string> parts = comm_.gather(packed);
  std::string().swap(packed);
  if (me_ != 0) return part;
  Summary s = std::move(part);
  s.per_agent.reserve(N_);
  s.arrived = 0;
  s.control = ControlStats{};
  s.counters.safety_violations = s.counters.collisions = s.counters.left_workspace = 0;
  for (std::string& bytes : parts) {
    Summary p = unpack_summary(bytes);
    std::string().swap(bytes);
    s.per_agent.insert(s.per_agent.end(), std::make_move_iterator(p.per_agent.begin()),
                       std::make_move_iterator(p.per_agent.end()));
    s.min_distance = std::min(s.min_distance, p.min_distance);
    s.min_clearance = std::min(s.min_clearance, p.min_clearance);
    s.max_speed = std::max(s.max_speed, p.max_speed);
    s.counters.safety_violations += p.counters.safety_violations;
    s.counters.collisions += p.counters.collisions;
    s.counters.left_workspace += p.counters.left_workspace;
    s.control += p.control;
  }
  std::sort(s.per_agent.begin(), s.per_agent.end(), [](const AgentOutcome& a, const AgentOutcome& b) { return a.id < b.id; });
  s.counters.barrier_increases = barrier_increases_;
  s.agents = N_;
  for (const AgentOutcome& a : s.per_agent) s.arrived += !std::isnan(a.arrival_time);
  s.all_arrived = s.arrived == N_;
  s.makespan = Summary{}.makespan;
  if (s.all_arrived) {
    s.makespan = 0.0;
    for (const AgentOutcome& a : s.per_agent) s.makespan = std::max(s.makespan, a.arrival_time);
  }
  s.agent_steps_per_second =
      s.wall_seconds > 0.0 ? static_cast<double>(s.agents) * static_cast<double>(s.steps) / s.wall_seconds : 0.0;
  s.arrival_over_bound = arrival_over_bound(s.per_agent);
  return s;
}

Summary SplitRun::run(SplitStats* stats) {
  const auto t0 = Clock::now();
  const ScopedThreads threads(std::max(opt_.threads, 1));
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  start();
  std::int64_t last = -1;
  for (;;) {
    if (tally_.interrupted && !st_.stopped()) stop(st_, "interrupted");
    record(last, false);
    if (st_.stopped()) break;
    step();
    if (opt_.progress && me_ == 0 && (st_.steps & 255) == 0)
      opt_.progress(st_.t, static_cast<std::size_t>(tally_.arrived), st_.min_distance_now);
    st_.wall_seconds = elapsed();
  }
  record(last, true);
  st_.wall_seconds = elapsed();
  stats_.halo = halo_;
  stats_.steps = st_.steps;
  if (stats) {  // the busiest process's figures
    *stats = stats_;
    for (const SplitStats& o : allgather(stats_)) {
      stats->owned_max = std::max(stats->owned_max, o.owned_max);
      stats->ghosts_max = std::max(stats->ghosts_max, o.ghosts_max);
      stats->bytes_sent = std::max(stats->bytes_sent, o.bytes_sent);
    }
  }
  return finish();
}

}  // namespace

Summary run_split(const Model& model, Comm& comm, const SplitOptions& options, SplitStats* stats) {
  if (const std::string why = why_not_split(model); !why.empty()) throw InputError("split run", "model", why);
  SplitRun run(model, comm, options);
  return run.run(stats);
}

}  // namespace ftnav::split
