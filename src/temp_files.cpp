#include "temp_files.hpp"

#include <unistd.h>

#include <atomic>
#include <cstring>

#include "ftnav/output.hpp"

namespace ftnav {

namespace {

// Fixed storage, copied in: a signal handler may run on any thread, at any time, also while
// the object that owns a path is being destroyed, so it reads only memory that never moves.
constexpr int kSlots = 64;
constexpr std::size_t kPathMax = 4096;
enum : int { kFree = 0, kFilling = 1, kLive = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  char path[kPathMax];
};
Slot slots[kSlots];
static_assert(std::atomic<int>::is_always_lock_free, "read from a signal handler");

}  // namespace

int detail::register_temporary(const std::string& path) noexcept {
  if (path.size() >= kPathMax) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!slots[i].state.compare_exchange_strong(expected, kFilling)) continue;
    std::memcpy(slots[i].path, path.c_str(), path.size() + 1);
    slots[i].state.store(kLive, std::memory_order_release);
    return i;
  }
  return -1;
}

void detail::unregister_temporary(int slot) noexcept {
  if (slot >= 0 && slot < kSlots) slots[slot].state.store(kFree, std::memory_order_release);
}

void remove_temporary_files() noexcept {
  for (Slot& s : slots)
    if (s.state.load(std::memory_order_acquire) == kLive) ::unlink(s.path);  // async-signal-safe
}

}  // namespace ftnav
