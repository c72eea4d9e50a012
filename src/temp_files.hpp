// The files a process must not leave behind (AtomicFile's temporaries, a run directory's lock
// file), kept where a signal handler can remove them: remove_temporary_files() (output.hpp).
#pragma once

#include <string>

namespace ftnav::detail {

/// Registers `path` for removal by remove_temporary_files(); returns its slot, or -1 when the
/// path is too long or every slot is taken (it is then only removed the ordinary way).
int register_temporary(const std::string& path) noexcept;
/// The file is gone or in place: a signal must not remove it any more.
void unregister_temporary(int slot) noexcept;

}  // namespace ftnav::detail
