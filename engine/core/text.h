#pragma once
// The one quoting rule for messages that echo bytes from files or the command line (paths, tokens, lines):
// printable ASCII and well-formed UTF-8 letters stay as they are; control bytes (newline, escape, ...),
// DEL, C1 controls and bytes that are not well-formed UTF-8 become \xNN. A message built from them stays
// one line and cannot drive the terminal. docs/cli.md, "Messages".
#include <cstddef>
#include <string>
#include <string_view>

namespace rescan::text {

// `s` with every unsafe byte written as \xNN (see above).
std::string printable(std::string_view s);

// printable(s) between single quotes, cut after `max_bytes` input bytes with "..." after the quote.
std::string quoted(std::string_view s, std::size_t max_bytes = 80);

}  // namespace rescan::text
