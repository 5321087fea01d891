// Text checks shared by every input parser and every message: UTF-8 validity (JSON results can
// only hold UTF-8), and a printable form of user text for the terminal (control characters, the
// bidirectional overrides that reorder what a terminal shows, and invalid bytes escaped).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace vservo {

/// Byte offset of the first byte that is not part of a valid UTF-8 sequence (overlong forms,
/// surrogates and code points above U+10FFFF are invalid), or std::string_view::npos.
std::size_t firstInvalidUtf8(std::string_view text);
inline bool isValidUtf8(std::string_view text) { return firstInvalidUtf8(text) == std::string_view::npos; }

/// `text` safe to print on one terminal line: C0 controls and DEL as \n, \t, \r, \xNN; the
/// bidirectional controls (U+202A-U+202E, U+2066-U+2069, U+200E, U+200F, U+061C) as \u202E;
/// bytes of invalid UTF-8 as \xFF. Everything else, valid non-ASCII letters included, is kept.
std::string printableText(std::string_view text);

}  // namespace vservo
