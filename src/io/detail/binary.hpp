#pragma once
// Internal: typed little/big-endian loads and stores for the binary formats
// (memcpy, so unaligned buffers are fine and there is no aliasing UB).

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

namespace rescuemap::io_detail {

template <typename T>
T byteswap_value(T v) {
  static_assert(std::is_trivially_copyable_v<T>);
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) {
    const unsigned char t = b[i];
    b[i] = b[sizeof(T) - 1 - i];
    b[sizeof(T) - 1 - i] = t;
  }
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <typename T>
T load(const char* p, bool big_endian) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (big_endian != (std::endian::native == std::endian::big)) v = byteswap_value(v);
  return v;
}

template <typename T>
void store(std::string& out, T v, bool big_endian) {
  if (big_endian != (std::endian::native == std::endian::big)) v = byteswap_value(v);
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

// double -> float without undefined behaviour: values beyond float's range become +-inf
// (a plain static_cast of 1e300 to float is UB, and UBSan's float-cast-overflow flags it).
inline float narrow_to_float(double v) {
  constexpr double kMax = 3.4028234663852886e38;  // FLT_MAX
  if (v > kMax) return __builtin_inff();
  if (v < -kMax) return -__builtin_inff();
  return static_cast<float>(v);
}

}  // namespace rescuemap::io_detail
