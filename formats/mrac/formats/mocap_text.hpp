// Internal to formats/: line-by-line text reading shared by the mocap readers (BVH, ASF, AMC).
// A LineReader keeps one reused line buffer and the line number; tokens are string_views into it.
#pragma once

#include <charconv>
#include <cmath>
#include <istream>
#include <string>
#include <string_view>

#include "mrac/mocap/skeleton_motion.hpp"

namespace mrac::formats::detail {

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

/// Splits off the next whitespace-separated token of `rest` (empty when none is left).
inline std::string_view nextToken(std::string_view& rest) {
  size_t a = 0;
  while (a < rest.size() && isSpace(rest[a])) ++a;
  size_t b = a;
  while (b < rest.size() && !isSpace(rest[b])) ++b;
  const std::string_view tok = rest.substr(a, b - a);
  rest.remove_prefix(b);
  return tok;
}

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k) {
    char x = a[k], y = b[k];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

/// Parses a whole token as a double. Returns false when it is not a number; sets `finite`.
inline bool parseDouble(std::string_view tok, double& out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const char* end = tok.data() + tok.size();
  const auto r = std::from_chars(tok.data(), end, out);
  return r.ec == std::errc() && r.ptr == end;
}

inline bool parseLong(std::string_view tok, long long& out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const char* end = tok.data() + tok.size();
  const auto r = std::from_chars(tok.data(), end, out);
  return r.ec == std::errc() && r.ptr == end;
}

/// Quotes a token for a message (cut at 40 characters).
inline std::string quoted(std::string_view tok) {
  // Control bytes (a binary file) are written as \xNN: a message never puts them on a terminal.
  std::string out = "'";
  for (size_t k = 0; k < tok.size() && k < 40; ++k) {
    const unsigned char c = static_cast<unsigned char>(tok[k]);
    if (c < 0x20 || c == 0x7f) {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + (tok.size() > 40 ? "...'" : "'");
}

/// Longest line the mocap readers accept: a frame line of the largest skeleton they take (100,000
/// joints × 6 channels) is under 8 MiB. A longer line (a binary file, a 1 GB line) is refused when it
/// passes the limit, before the reader holds more than this much of it.
constexpr size_t kMaxLineBytes = size_t{16} << 20;

class LineReader {
 public:
  LineReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {}

  /// Reads the next line (trailing CR removed). False at the end of the stream. Throws MocapError
  /// for a line longer than kMaxLineBytes.
  bool next() {
    line_.clear();
    // getline into a fixed chunk: a line is appended chunk by chunk, so its length is checked as it
    // grows instead of after std::getline has allocated all of it.
    char chunk[4096];
    for (;;) {
      in_.getline(chunk, sizeof chunk);
      const auto n = static_cast<size_t>(in_.gcount());
      if (!in_.fail()) {  // the line ended: at '\n' (counted in gcount, not stored) or at the end of the stream
        line_.append(chunk, in_.eof() ? n : n - 1);
        break;
      }
      if (in_.eof()) {  // nothing more: the end of the stream (or of a last line without '\n')
        if (n == 0 && line_.empty()) return false;
        line_.append(chunk, n);
        break;
      }
      if (in_.bad()) fail("read error");
      in_.clear(in_.rdstate() & ~std::ios::failbit);  // the chunk is full: the line goes on
      line_.append(chunk, n);
      if (line_.size() > kMaxLineBytes)
        throw MocapError(source_, number_ + 1,
                         "the line is longer than " + std::to_string(kMaxLineBytes >> 20) +
                             " MiB: not a mocap text file, or a corrupted one");
    }
    ++number_;
    bytes_ += static_cast<long long>(line_.size()) + 1;
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();
    return true;
  }
  const std::string& line() const { return line_; }
  long number() const { return number_; }
  long long bytesRead() const { return bytes_; }
  const std::string& source() const { return source_; }

  [[noreturn]] void fail(const std::string& what) const { throw MocapError(source_, number_, what); }
  [[noreturn]] void failAt(long line, const std::string& what) const { throw MocapError(source_, line, what); }

  /// A finite number or an error naming what it was meant to be.
  double parseNumber(std::string_view tok, const std::string& what) const {
    double x = 0;
    if (tok.empty()) fail("expected " + what + ", the line ends");
    if (!parseDouble(tok, x)) fail("expected " + what + ", got " + quoted(tok));
    if (!std::isfinite(x)) fail(what + " is " + quoted(tok) + ", not a finite number");
    return x;
  }

 private:
  std::istream& in_;
  std::string source_;
  std::string line_;
  long number_ = 0;
  long long bytes_ = 0;
};

}  // namespace mrac::formats::detail
