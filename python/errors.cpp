#include "errors.hpp"

#include <array>

namespace py = pybind11;

namespace ps::python {

namespace {

// Kept for the life of the process: the module is never unloaded.
std::array<PyObject*, 5> exception_types{};

PyObject* type_of(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::usage: return exception_types[0];
    case ErrorKind::bad_input: return exception_types[1];
    case ErrorKind::io: return exception_types[2];
    case ErrorKind::unsupported: return exception_types[3];
    case ErrorKind::internal: break;
  }
  return exception_types[4];
}

// Stable names for Python code to test (to_string's are for people).
const char* kind_name(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::usage: return "usage";
    case ErrorKind::bad_input: return "bad_input";
    case ErrorKind::io: return "io";
    case ErrorKind::unsupported: return "unsupported";
    case ErrorKind::internal: break;
  }
  return "internal";
}

PyObject* new_type(py::module_& module, const char* name, const char* doc, py::handle bases) {
  const std::string qualified = std::string("puppetsearch.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (type == nullptr) throw py::error_already_set();
  module.add_object(name, py::handle(type));  // add_object takes its own reference
  return type;
}

}  // namespace

void register_errors(py::module_& module) {
  PyObject* base = new_type(module, "Error",
                            "Base of the module's errors; str() is the command line's message "
                            "(file:line:column: problem). Attributes: kind, message, file, line, "
                            "column, exit_code.",
                            py::handle(PyExc_Exception));
  auto pair = [&](PyObject* other) { return py::make_tuple(py::handle(base), py::handle(other)); };
  exception_types[0] = new_type(module, "UsageError", "A malformed request (bad option, range, shape).",
                                pair(PyExc_ValueError));
  exception_types[1] = new_type(module, "BadInputError", "A malformed input file; file and line say where.",
                                pair(PyExc_ValueError));
  exception_types[2] = new_type(module, "FileError",
                                "The file system refused: a missing file, no permission, a full disk.",
                                pair(PyExc_OSError));
  exception_types[3] = new_type(module, "UnsupportedError",
                                "Well-formed input this program cannot handle (a rig that is not a humanoid).",
                                py::make_tuple(py::handle(base)));
  exception_types[4] = new_type(module, "InternalError", "A bug in puppetsearch.", py::make_tuple(py::handle(base)));
  // The name the module's first design used for a missing file.
  module.add_object("NotFoundError", py::handle(exception_types[2]));
}

void raise(const Error& error) {
  py::handle type(type_of(error.kind));
  py::object instance = type(error.describe());
  instance.attr("kind") = kind_name(error.kind);
  instance.attr("message") = error.message;
  instance.attr("file") = error.file.empty() ? py::object(py::none()) : py::object(py::str(error.file));
  instance.attr("line") = error.line;
  instance.attr("column") = error.column;
  instance.attr("exit_code") = exit_code(error.kind);
  PyErr_SetObject(type.ptr(), instance.ptr());
  throw py::error_already_set();
}

}  // namespace ps::python
