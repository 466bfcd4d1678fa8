// _grainfit: the C++ side of the `grainfit` Python package (python/grainfit/__init__.py holds
// the documented functions; these are thin calls into the grainfit libraries).
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "grainfit/build_info.hpp"

PYBIND11_MODULE(_grainfit, m) {
  m.doc() = "grainfit's C++ libraries (use the grainfit package, not this module)";
  grainfit::python::add_scene_bindings(m);
  grainfit::python::add_calibrate_bindings(m);
  const grainfit::BuildInfo b = grainfit::build_info();
  m.attr("__version__") = b.version;
  m.attr("build_info") = pybind11::dict(pybind11::arg("version") = b.version, pybind11::arg("commit") = b.commit,
                                        pybind11::arg("build_type") = b.build_type,
                                        pybind11::arg("compiler") = b.compiler, pybind11::arg("flags") = b.flags);
}
