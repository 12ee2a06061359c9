// puppetsearch.Recorder (recorder.cpp).
#pragma once

#include <pybind11/pybind11.h>

namespace ps::python {

void register_recorder(pybind11::module_& module);

}  // namespace ps::python
