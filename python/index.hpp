// puppetsearch.Index (index.cpp).
#pragma once

#include <pybind11/pybind11.h>

namespace ps::python {

void register_index(pybind11::module_& module);

}  // namespace ps::python
