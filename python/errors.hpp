// The module's exceptions: one class per ErrorKind under puppetsearch.Error, each
// carrying the command line's message (Error::describe: file, line, problem) and
// the error's parts as attributes.
#pragma once

#include <utility>

#include <pybind11/pybind11.h>

#include "core/error.hpp"

namespace ps::python {

void register_errors(pybind11::module_& module);

// Raises the error's Python exception (the GIL must be held).
[[noreturn]] void raise(const Error& error);

template <typename T>
T unwrap(Expected<T>&& value) {
  if (!value) raise(value.error());
  return std::move(*value);
}
inline void check(const Status& status) {
  if (!status) raise(status.error());
}

}  // namespace ps::python
