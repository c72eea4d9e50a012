// SHA-256 (FIPS 180-4) for the run manifest (run.json, include/ftnav/run_dir.hpp). Written here
// rather than taken from OpenSSL's libcrypto: libftnav is installed as a static library with a
// CMake package, so a new link dependency would reach every consumer (the package config, the
// Python module, pip builds), for about 100 lines tested against the FIPS 180-2 vectors
// (tests/run_directory_test.cpp).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace ftnav {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t bytes);
  /// The digest of everything given to update(), in lowercase hex. Ends the object's use.
  std::string hex_digest();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buf_{};
  std::size_t used_ = 0;       // bytes in buf_
  std::uint64_t total_ = 0;    // bytes given so far
};

std::string sha256_hex(std::string_view data);

/// The SHA-256 of a file's bytes (hex), and its size in `bytes`. Throws IoError when it cannot
/// be read.
std::string sha256_file(const std::filesystem::path& path, std::uintmax_t& bytes);

}  // namespace ftnav
