#pragma once
// Private to engine/io: PLY scalar types, their sizes, and unaligned endian-aware loads and stores.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>

namespace rescan::io::detail {

enum class PlyType : std::uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

// Both spellings of every PLY type (char/int8, uchar/uint8, ...). nullopt for anything else.
inline std::optional<PlyType> parseType(std::string_view s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUint8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUint16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUint32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

inline constexpr std::size_t typeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

inline constexpr bool isIntegral(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

inline constexpr const char* typeName(PlyType t) {
  switch (t) {
    case PlyType::kInt8: return "char";
    case PlyType::kUint8: return "uchar";
    case PlyType::kInt16: return "short";
    case PlyType::kUint16: return "ushort";
    case PlyType::kInt32: return "int";
    case PlyType::kUint32: return "uint";
    case PlyType::kFloat32: return "float";
    case PlyType::kFloat64: return "double";
  }
  return "?";
}

// Range of the integer types as doubles (every PLY integer type is exact in a double).
inline constexpr double typeMin(PlyType t) {
  switch (t) {
    case PlyType::kInt8: return -128.0;
    case PlyType::kInt16: return -32768.0;
    case PlyType::kInt32: return -2147483648.0;
    default: return 0.0;
  }
}
inline constexpr double typeMax(PlyType t) {
  switch (t) {
    case PlyType::kInt8: return 127.0;
    case PlyType::kUint8: return 255.0;
    case PlyType::kInt16: return 32767.0;
    case PlyType::kUint16: return 65535.0;
    case PlyType::kInt32: return 2147483647.0;
    case PlyType::kUint32: return 4294967295.0;
    default: return 0.0;
  }
}

template <std::size_t N>
struct UintOfSize;
template <>
struct UintOfSize<1> { using type = std::uint8_t; };
template <>
struct UintOfSize<2> { using type = std::uint16_t; };
template <>
struct UintOfSize<4> { using type = std::uint32_t; };
template <>
struct UintOfSize<8> { using type = std::uint64_t; };

template <typename U>
inline U byteSwap(U u) {
  if constexpr (sizeof(U) == 1) return u;
  else if constexpr (sizeof(U) == 2) return __builtin_bswap16(u);
  else if constexpr (sizeof(U) == 4) return __builtin_bswap32(u);
  else return __builtin_bswap64(u);
}

// Unaligned load of a T stored with (Swap = true) or without byte swapping relative to the host.
template <typename T, bool Swap>
inline T load(const char* p) {
  if constexpr (!Swap || sizeof(T) == 1) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
  } else {
    using U = typename UintOfSize<sizeof(T)>::type;
    U u;
    std::memcpy(&u, p, sizeof u);
    u = byteSwap(u);
    T v;
    std::memcpy(&v, &u, sizeof v);
    return v;
  }
}

template <typename T, bool Swap>
inline void store(char* p, T v) {
  if constexpr (!Swap || sizeof(T) == 1) {
    std::memcpy(p, &v, sizeof v);
  } else {
    using U = typename UintOfSize<sizeof(T)>::type;
    U u;
    std::memcpy(&u, &v, sizeof u);
    u = byteSwap(u);
    std::memcpy(p, &u, sizeof u);
  }
}

// Any PLY scalar as a double (exact for every PLY type).
inline double loadAsDouble(PlyType t, bool swap, const char* p) {
  switch (t) {
    case PlyType::kInt8: return load<std::int8_t, false>(p);
    case PlyType::kUint8: return load<std::uint8_t, false>(p);
    case PlyType::kInt16: return swap ? load<std::int16_t, true>(p) : load<std::int16_t, false>(p);
    case PlyType::kUint16: return swap ? load<std::uint16_t, true>(p) : load<std::uint16_t, false>(p);
    case PlyType::kInt32: return swap ? load<std::int32_t, true>(p) : load<std::int32_t, false>(p);
    case PlyType::kUint32: return swap ? load<std::uint32_t, true>(p) : load<std::uint32_t, false>(p);
    case PlyType::kFloat32: return swap ? load<float, true>(p) : load<float, false>(p);
    case PlyType::kFloat64: return swap ? load<double, true>(p) : load<double, false>(p);
  }
  return 0.0;
}

inline constexpr bool hostIsLittleEndian() {
  return std::endian::native == std::endian::little;
}

}  // namespace rescan::io::detail
