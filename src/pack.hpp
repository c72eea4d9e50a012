// A run's Summary as bytes and back, exactly (every double bit for bit, NaN and infinity
// included), for sending it between processes (src/mpi/: a suite spread over MPI ranks).
// Not a file format: both ends run the same build (src/mpi/cluster.cpp checks that).
#pragma once

#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "ftnav/error.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {

/// Values appended as their bytes (the same build reads them back with ByteReader): scalars,
/// strings and vectors of doubles with their lengths; list() a vector of anything, each
/// element by a function of the caller's.
struct ByteWriter {
  std::string out;
  template <class T>
  void scalar(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  /// n values of T from p, without their count
  template <class T>
  void raw(const T* p, std::size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (n > 0) out.append(reinterpret_cast<const char*>(p), n * sizeof(T));
  }
  template <class T>
    requires std::is_arithmetic_v<T>
  void operator()(T& v) {
    scalar(v);
  }
  void operator()(std::string& v) {
    scalar(v.size());
    out.append(v);
  }
  void operator()(std::vector<double>& v) {
    scalar(v.size());
    raw(v.data(), v.size());
  }
  template <class T, class F>
  void list(std::vector<T>& v, F&& each) {
    scalar(v.size());
    for (T& x : v) each(x);
  }
};

/// What a ByteWriter wrote, read in the same order. Throws IoError naming `what` when the
/// bytes end too soon or a length points past their end.
struct ByteReader {
  std::string_view in;
  const char* what = "message";
  void take(void* to, std::size_t bytes) {
    if (in.size() < bytes)
      throw IoError(std::string(what) + ": truncated (" + std::to_string(in.size()) + " bytes left, " +
                    std::to_string(bytes) + " needed)");
    if (bytes == 0) return;  // an empty string's or vector's data() may be null
    std::memcpy(to, in.data(), bytes);
    in.remove_prefix(bytes);
  }
  template <class T>
  void scalar(T& v) {
    take(&v, sizeof v);
  }
  template <class T>
  T get() {
    T v{};
    scalar(v);
    return v;
  }
  /// n values of T into p (the count known to both ends)
  template <class T>
  void raw(T* p, std::size_t n) {
    take(p, n * sizeof(T));
  }
  std::size_t count(std::size_t element) {
    std::size_t n = 0;
    scalar(n);
    if (element > 0 && n > in.size() / element)
      throw IoError(std::string(what) + ": a length of " + std::to_string(n) + " past its end");
    return n;
  }
  template <class T>
    requires std::is_arithmetic_v<T>
  void operator()(T& v) {
    scalar(v);
  }
  void operator()(std::string& v) {
    v.resize(count(1));
    take(v.data(), v.size());
  }
  void operator()(std::vector<double>& v) {
    v.resize(count(sizeof(double)));
    take(v.data(), v.size() * sizeof(double));
  }
  template <class T, class F>
  void list(std::vector<T>& v, F&& each) {
    v.resize(count(1));
    for (T& x : v) each(x);
  }
};

/// Every field of s, in declaration order.
std::string pack(const Summary& s);

/// The Summary that pack wrote into bytes. Throws IoError if bytes is not one (truncated,
/// or longer).
Summary unpack_summary(std::string_view bytes);

}  // namespace ftnav
