// The line a JSON parse error is about, for messages "file: line N: ..." (robot configs, --params).
// nlohmann's parse_error has a byte offset; its out_of_range (a number beyond double, 1e999) has none
// but quotes the token: the first line holding it is the place.
#pragma once

#include <algorithm>
#include <string>

namespace mrac::formats {

/// `byte`: the parser's byte offset (1-based, 0 when it has none); `what`: the exception's message.
inline long jsonErrorLine(const std::string& text, size_t byte, const std::string& what) {
  size_t at = std::min(byte, text.size());
  if (byte == 0) {
    const size_t q0 = what.find("parsing '"), q1 = q0 == std::string::npos ? q0 : what.find('\'', q0 + 9);
    if (q1 == std::string::npos) return 1;
    const size_t found = text.find(what.substr(q0 + 9, q1 - q0 - 9));
    if (found == std::string::npos) return 1;
    at = found + 1;
  }
  return 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(at ? at - 1 : 0), '\n'));
}

}  // namespace mrac::formats
