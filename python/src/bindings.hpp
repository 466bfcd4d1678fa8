#pragma once
// The parts of the _grainfit extension module, each adding its functions.
#include <pybind11/pybind11.h>

namespace grainfit::python {

void add_scene_bindings(pybind11::module_& m);
void add_calibrate_bindings(pybind11::module_& m);

}  // namespace grainfit::python
