#include "interrupt.hpp"

namespace grainfit::python {

bool InterruptCheck::keep_going() {
  if (error_) return false;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < interval_) return true;
  last_ = now;
  pybind11::gil_scoped_acquire gil;
  // Runs the handlers of signals that arrived (only in the main thread; elsewhere it returns 0).
  if (PyErr_CheckSignals() != 0) {
    error_.emplace();  // fetches (and clears) the exception the handler raised
    return false;
  }
  return true;
}

void InterruptCheck::rethrow_if_interrupted() {
  if (!error_) return;
  pybind11::error_already_set e = std::move(*error_);
  error_.reset();
  throw e;
}

}  // namespace grainfit::python
