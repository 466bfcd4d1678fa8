#pragma once
// C++ values as Python ones: columns as NumPy arrays, tables as {name: array} with their units.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <vector>

#include "grainfit/hdf5/hdf5_io.hpp"

namespace grainfit::python {

/// A copy of `v` as a 1-D float64 array.
inline pybind11::array_t<double> to_array(const std::vector<double>& v) {
  pybind11::array_t<double> a(static_cast<pybind11::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

/// {column name: array}, in the table's column order.
inline pybind11::dict table_columns(const Table& t) {
  pybind11::dict d;
  for (std::size_t c = 0; c < t.names.size(); ++c) d[pybind11::str(t.names[c])] = to_array(t.columns[c]);
  return d;
}

/// {column name: unit}.
inline pybind11::dict table_units(const Table& t) {
  pybind11::dict d;
  for (std::size_t c = 0; c < t.names.size(); ++c) d[pybind11::str(t.names[c])] = pybind11::str(t.units[c]);
  return d;
}

}  // namespace grainfit::python
