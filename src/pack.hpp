// A run's Summary as bytes and back, exactly (every double bit for bit, NaN and infinity
// included), for sending it between processes (src/mpi/: a suite spread over MPI ranks).
// Not a file format: both ends run the same build (src/mpi/cluster.cpp checks that).
#pragma once

#include <string>
#include <string_view>

#include "ftnav/summary.hpp"

namespace ftnav {

/// Every field of s, in declaration order.
std::string pack(const Summary& s);

/// The Summary that pack wrote into bytes. Throws IoError if bytes is not one (truncated,
/// or longer).
Summary unpack_summary(std::string_view bytes);

}  // namespace ftnav
