#include "core/text.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <charconv>
#include <cmath>

namespace ps {

namespace {
bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; }
}  // namespace

TextScanner::TextScanner(std::string_view text, std::string file_name)
    : text_(text), file_(std::move(file_name)) {}

bool TextScanner::next_line() {
  if (next_ >= text_.size()) {
    line_ = {};
    cursor_ = 0;
    return false;
  }
  std::size_t end = next_;
  while (end < text_.size() && text_[end] != '\n' && text_[end] != '\r') ++end;
  line_ = text_.substr(next_, end - next_);
  if (end < text_.size()) {
    if (text_[end] == '\r' && end + 1 < text_.size() && text_[end + 1] == '\n') ++end;
    ++end;
  }
  next_ = end;
  cursor_ = 0;
  ++line_number_;
  return true;
}

bool TextScanner::next_token(std::string_view& token) {
  while (cursor_ < line_.size() && is_blank(line_[cursor_])) ++cursor_;
  if (cursor_ >= line_.size()) return false;
  const std::size_t start = cursor_;
  while (cursor_ < line_.size() && !is_blank(line_[cursor_])) ++cursor_;
  token = line_.substr(start, cursor_ - start);
  return true;
}

bool TextScanner::next_token_any(std::string_view& token) {
  for (;;) {
    if (line_number_ > 0 && next_token(token)) return true;
    if (!next_line()) return false;
  }
}

std::string_view TextScanner::rest_of_line() {
  std::string_view rest = line_.substr(cursor_);
  cursor_ = line_.size();
  while (!rest.empty() && is_blank(rest.front())) rest.remove_prefix(1);
  while (!rest.empty() && is_blank(rest.back())) rest.remove_suffix(1);
  return rest;
}

int TextScanner::column_of(std::string_view token) const {
  if (token.data() < line_.data() || token.data() > line_.data() + line_.size()) return 0;
  return static_cast<int>(token.data() - line_.data()) + 1;
}

Expected<double> TextScanner::parse_double(std::string_view token) const {
  std::string_view digits = token;
  if (!digits.empty() && digits.front() == '+') {
    digits.remove_prefix(1);
    if (!digits.empty() && (digits.front() == '-' || digits.front() == '+')) digits = {};
  }
  double value = 0.0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec == std::errc::result_out_of_range) {
    return error_at(token, "number out of range: {}", quoted(token));
  }
  if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty()) {
    return error_at(token, "expected a number, found {}", quoted(token));
  }
  if (!std::isfinite(value)) {
    return error_at(token, "non-finite number {}", quoted(token));
  }
  return value;
}

Expected<long long> TextScanner::parse_integer(std::string_view token) const {
  std::string_view digits = token;
  if (!digits.empty() && digits.front() == '+') {
    digits.remove_prefix(1);
    if (!digits.empty() && (digits.front() == '-' || digits.front() == '+')) digits = {};
  }
  long long value = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec == std::errc::result_out_of_range) {
    return error_at(token, "integer out of range: {}", quoted(token));
  }
  if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty()) {
    return error_at(token, "expected an integer, found {}", quoted(token));
  }
  return value;
}

namespace {

// Length of the well-formed UTF-8 sequence at text[at], or 0 if it is malformed
// (the ranges of the Unicode standard's table 3-7).
std::size_t utf8_sequence_length(std::string_view text, std::size_t at) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[at + i]); };
  const unsigned char lead = byte(0);
  if (lead < 0x80) return 1;
  std::size_t length = 0;
  unsigned char low = 0x80, high = 0xBF;  // allowed range of the second byte
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    if (lead == 0xE0) low = 0xA0;   // overlong
    if (lead == 0xED) high = 0x9F;  // surrogates
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    if (lead == 0xF0) low = 0x90;   // overlong
    if (lead == 0xF4) high = 0x8F;  // past U+10FFFF
  } else {
    return 0;
  }
  if (at + length > text.size()) return 0;
  if (byte(1) < low || byte(1) > high) return 0;
  for (std::size_t i = 2; i < length; ++i) {
    if (byte(i) < 0x80 || byte(i) > 0xBF) return 0;
  }
  return length;
}

}  // namespace

std::size_t invalid_utf8_at(std::string_view text) {
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t length = utf8_sequence_length(text, at);
    if (length == 0) return at;
    at += length;
  }
  return std::string_view::npos;
}

std::string valid_utf8(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t length = utf8_sequence_length(text, at);
    if (length == 0) {
      out += "\xEF\xBF\xBD";  // U+FFFD
      ++at;
    } else {
      out.append(text.substr(at, length));
      at += length;
    }
  }
  return out;
}

std::string quoted(std::string_view token) {
  std::string out = "'";
  std::size_t shown = 0;
  for (std::size_t at = 0; at < token.size();) {
    if (++shown > 40) {
      out += "...";
      break;
    }
    const auto byte = static_cast<unsigned char>(token[at]);
    // Bytes that are not UTF-8 are escaped too, so that messages stay valid UTF-8.
    const std::size_t length = utf8_sequence_length(token, at);
    if (byte < 0x20 || byte == 0x7F || length == 0) {
      out += fmt::format("\\x{:02X}", byte);
      ++at;
    } else {
      out.append(token.substr(at, length));
      at += length;
    }
  }
  out += "'";
  return out;
}

namespace {

// A control character no text format here allows: below 0x20 and not one of \t \n \v
// \f \r (9 to 13).
inline bool binary_byte(char c) {
  const auto byte = static_cast<unsigned char>(c);
  return byte < 0x20 && static_cast<unsigned char>(byte - 9) > 4;
}

}  // namespace

bool looks_binary(std::string_view text) {
  std::size_t at = 0;
#if defined(__SSE2__)
  // 16 bytes at a time (a byte at a time was 8% of a take file's way to a query model,
  // now under 1%): unsigned b < 0x20 and b - 9 <= 4 as min(b, limit) == b.
  const __m128i below = _mm_set1_epi8(0x1f), nine = _mm_set1_epi8(9), four = _mm_set1_epi8(4);
  for (; at + 16 <= text.size(); at += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(text.data() + at));
    const __m128i control = _mm_cmpeq_epi8(_mm_min_epu8(v, below), v);
    const __m128i shifted = _mm_sub_epi8(v, nine);
    const __m128i spacing = _mm_cmpeq_epi8(_mm_min_epu8(shifted, four), shifted);
    if (_mm_movemask_epi8(_mm_andnot_si128(spacing, control)) != 0) return true;
  }
#endif
  for (; at < text.size(); ++at) {
    if (binary_byte(text[at])) return true;
  }
  return false;
}

}  // namespace ps
