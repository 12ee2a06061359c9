// puppetsearch.read_motion, read_take, write_take and import_files (motion.cpp).
#pragma once

#include <pybind11/pybind11.h>

namespace ps::python {

void register_motion(pybind11::module_& module);

}  // namespace ps::python
