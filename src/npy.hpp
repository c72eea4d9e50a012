// Private to the library: the NumPy file header that NpyRecorder (output.cpp) writes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ftnav {

/// The header of a NumPy .npy file (format 1.0) of little-endian float64 in C order with the
/// given shape, padded so that the data starts at byte 128 (room for any shape of up to three
/// 20-digit extents, so it can be rewritten in place when the first extent is known).
std::string npy_header(const std::vector<std::int64_t>& shape);

}  // namespace ftnav
