#pragma once
// Private to engine/io's PLY reader: the one-line IoError messages ("<path>: <what>") and their pieces,
// overflow-free size arithmetic for the truncation checks, and the separators of ascii data.
#include <cstdint>
#include <string>
#include <string_view>

namespace rescan::io::detail {

[[noreturn]] void fail(const std::string& path, const std::string& what);

// A token from the file, quoted for a one-line message by the engine's one rule (text::quoted), cut at 40 bytes.
std::string quote(std::string_view s);

// A number for a message: integral values without a fraction, others in their shortest exact form.
std::string num(double v);
std::string num(std::uint64_t v);

// a * b <= limit, without overflow.
inline bool productFits(std::uint64_t a, std::uint64_t b, std::uint64_t limit) { return b == 0 || a <= limit / b; }
// a * b for a message ("more than 18446744073709551615" when it overflows).
std::string productString(std::uint64_t a, std::uint64_t b);

// Separators between ascii tokens (a newline ends a row and is not one of them).
inline bool isSep(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

}  // namespace rescan::io::detail
