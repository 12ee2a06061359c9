// Errors as values: what went wrong, where (file:line:column) and of which kind.
// The command line maps each kind to one exit code (see exit_code()).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include <fmt/format.h>

namespace ps {

enum class ErrorKind {
  usage,        // the caller asked for something malformed (bad option, bad range)
  bad_input,    // an input file is malformed; file/line/column say where
  io,           // the file system refused (missing file, permission, full disk)
  unsupported,  // well-formed input this program cannot handle (e.g. unmapped joints)
  internal,     // a bug
};

const char* to_string(ErrorKind kind);

// Process exit status for an error of this kind: usage 2, bad_input 3, io 4,
// unsupported 5, internal 70.
int exit_code(ErrorKind kind);

struct Error {
  ErrorKind kind = ErrorKind::internal;
  std::string message;
  std::string file;  // empty when the error is not about a file
  int line = 0;      // 1-based, 0 when unknown
  int column = 0;    // 1-based, 0 when unknown

  // "file:line:column: message", leaving out the parts that are unknown.
  std::string describe() const;
};

template <typename... Args>
Error make_error(ErrorKind kind, fmt::format_string<Args...> format, Args&&... args) {
  return Error{kind, fmt::format(format, std::forward<Args>(args)...), {}, 0, 0};
}

// An error about a file as a whole (no line known): "path: message".
template <typename... Args>
Error file_error(ErrorKind kind, std::string file, fmt::format_string<Args...> format,
                 Args&&... args) {
  return Error{kind, fmt::format(format, std::forward<Args>(args)...), std::move(file), 0, 0};
}

// An error about a place in a file: file:line:column (line and column 1-based, 0 when
// unknown).
template <typename... Args>
Error located_error(ErrorKind kind, std::string file, int line, int column,
                    fmt::format_string<Args...> format, Args&&... args) {
  return Error{kind, fmt::format(format, std::forward<Args>(args)...), std::move(file), line,
               column};
}

// The same error with "context: " before its message (e.g. "behaviour 12: "), and
// its file set to `file` when it names none.
Error with_context(Error error, std::string_view context, std::string_view file = {});

template <typename... Args>
Error input_error(std::string file, int line, int column, fmt::format_string<Args...> format,
                  Args&&... args) {
  return Error{ErrorKind::bad_input, fmt::format(format, std::forward<Args>(args)...),
               std::move(file), line, column};
}

// A value or the error that prevented it. Deliberately small: has_value(), value(),
// error(), and operator bool / * / -> like std::expected.
template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT
  Expected(Error error) : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

  bool has_value() const { return state_.index() == 0; }
  explicit operator bool() const { return has_value(); }
  T& value() & { return std::get<0>(state_); }
  const T& value() const& { return std::get<0>(state_); }
  T&& value() && { return std::get<0>(std::move(state_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  const Error& error() const { return std::get<1>(state_); }
  Error&& take_error() { return std::get<1>(std::move(state_)); }

 private:
  std::variant<T, Error> state_;
};

// Expected<void>: success, or an error.
struct Ok {};
using Status = Expected<Ok>;
inline Status ok() { return Ok{}; }

}  // namespace ps
