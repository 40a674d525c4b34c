#pragma once
/// Text from outside (a file's bytes, a command-line value) quoted into a message: control
/// characters escaped so that no escape sequence from a file reaches the terminal raw, and
/// the length capped so that a 700 KB line never becomes a 700 KB error line.

#include <cstddef>
#include <string>
#include <string_view>

namespace tofarm::common {

/// `text` with every control character (C0, DEL, and the C1 range U+0080–U+009F written in
/// UTF-8) written as \n, \r, \t or \xNN and a backslash as \\; when the text is longer than
/// `max_bytes` it is cut (never inside a UTF-8 sequence) and "… (N more bytes)" follows.
std::string EscapeForMessage(std::string_view text, std::size_t max_bytes);

/// `'` + EscapeForMessage(text, max_bytes) + `'`, for one value in a message.
std::string Quote(std::string_view text, std::size_t max_bytes = 48);

}  // namespace tofarm::common
