#include "core/error.hpp"

namespace ps {

const char* to_string(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::usage: return "usage error";
    case ErrorKind::bad_input: return "bad input";
    case ErrorKind::io: return "I/O error";
    case ErrorKind::unsupported: return "unsupported";
    case ErrorKind::internal: return "internal error";
  }
  return "error";
}

int exit_code(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::usage: return 2;
    case ErrorKind::bad_input: return 3;
    case ErrorKind::io: return 4;
    case ErrorKind::unsupported: return 5;
    case ErrorKind::internal: return 70;
  }
  return 1;
}

Error with_context(Error error, std::string_view context, std::string_view file) {
  if (!context.empty()) error.message = fmt::format("{}: {}", context, error.message);
  if (error.file.empty() && !file.empty()) error.file = std::string(file);
  return error;
}

std::string Error::describe() const {
  std::string out;
  if (!file.empty()) {
    out = file;
    if (line > 0) {
      out += fmt::format(":{}", line);
      if (column > 0) out += fmt::format(":{}", column);
    }
    out += ": ";
  }
  out += message;
  return out;
}

}  // namespace ps
