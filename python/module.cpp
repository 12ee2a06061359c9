// The puppetsearch Python module: the library's use cases with numpy arrays in and
// out (docs/python.md).
#include <pybind11/pybind11.h>

#include "errors.hpp"
#include "index.hpp"
#include "motion.hpp"
#include "recorder.hpp"

PYBIND11_MODULE(puppetsearch, m) {
  m.doc() = "Find motion capture clips by acting them out with a puppet, or by example.";
  m.attr("__version__") = PUPPETSEARCH_VERSION;
  ps::python::register_errors(m);
  ps::python::register_index(m);
  ps::python::register_motion(m);
  ps::python::register_recorder(m);
}
