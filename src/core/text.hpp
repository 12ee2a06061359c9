// A scanner for the line-oriented text formats (BVH, ASF, AMC, take files): lines
// ending in \n, \r\n or a lone \r, tokens separated by spaces or tabs, and
// locale-independent number parsing that rejects non-finite values. Every error it
// makes names the file, line and column.
#pragma once

#include <string>
#include <string_view>

#include "core/error.hpp"

namespace ps {

class TextScanner {
 public:
  TextScanner(std::string_view text, std::string file_name);

  // Moves to the next line (the first call moves to line 1). False at the end.
  bool next_line();
  // The current line without its terminator, and its 1-based number.
  std::string_view line() const { return line_; }
  int line_number() const { return line_number_; }
  bool at_end() const { return next_ >= text_.size(); }

  // The next space- or tab-separated token on the current line; false if none is left.
  bool next_token(std::string_view& token);
  // The next token, moving on to following lines as needed; false at the end of text.
  bool next_token_any(std::string_view& token);
  // What is left of the current line, trimmed.
  std::string_view rest_of_line();

  // 1-based column of a token that points into the current line.
  int column_of(std::string_view token) const;

  // Parses a whole token as a finite number (a leading '+' is allowed).
  Expected<double> parse_double(std::string_view token) const;
  Expected<long long> parse_integer(std::string_view token) const;

  // A bad_input error at the token (or at the start of the line if token is empty).
  template <typename... Args>
  Error error_at(std::string_view token, fmt::format_string<Args...> format,
                 Args&&... args) const {
    return input_error(file_, line_number_, token.empty() ? 0 : column_of(token), format,
                       std::forward<Args>(args)...);
  }
  template <typename... Args>
  Error error_here(fmt::format_string<Args...> format, Args&&... args) const {
    return input_error(file_, line_number_, 0, format, std::forward<Args>(args)...);
  }

  const std::string& file_name() const { return file_; }

 private:
  std::string_view text_;
  std::string file_;
  std::size_t next_ = 0;      // offset of the next line's first byte
  std::string_view line_;
  std::size_t cursor_ = 0;    // offset inside line_
  int line_number_ = 0;
};

// A printable rendering of a token for messages: non-printable bytes as \xNN, cut
// after 40 bytes.
// (The std::string and const char* overloads win over std::quoted, which argument-
// dependent lookup would otherwise pick for those types.)
std::string quoted(std::string_view token);
inline std::string quoted(const std::string& token) { return quoted(std::string_view(token)); }
inline std::string quoted(const char* token) { return quoted(std::string_view(token)); }

// Offset of the first byte that is not part of well-formed UTF-8 (overlong forms,
// surrogates and code points past U+10FFFF count as malformed), or npos if the whole
// text is UTF-8. Text that JSON output will carry must pass (nlohmann throws on it).
std::size_t invalid_utf8_at(std::string_view text);
// The text with every malformed byte replaced by U+FFFD, for names made from paths.
std::string valid_utf8(std::string_view text);

// True if the text holds a NUL byte or other control characters that no text
// format here allows (tab, CR and LF excepted).
bool looks_binary(std::string_view text);

}  // namespace ps
