#pragma once
// Ctrl-C while a simulation runs without the GIL. Python's own SIGINT handler only sets a flag;
// its KeyboardInterrupt is raised when the interpreter next runs handlers. The engine's progress
// callbacks (between steps) take the GIL briefly now and then to run them, and stop the run
// cleanly when one raised; the exception is raised again once the run has returned.
#include <pybind11/pybind11.h>

#include <chrono>
#include <functional>
#include <optional>

namespace grainfit::python {

class InterruptCheck {
 public:
  /// Signal handlers run at most once per `interval_s` of wall time (each check takes the GIL).
  explicit InterruptCheck(double interval_s = 0.1) : interval_(interval_s) {}

  /// From a progress callback, the GIL released: false once a handler raised (stop the run).
  bool keep_going();

  /// With the GIL held, after the run: raises what the handler raised (KeyboardInterrupt).
  void rethrow_if_interrupted();

  bool interrupted() const { return error_.has_value(); }

 private:
  std::chrono::duration<double> interval_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  /// The handler's exception, taken off the interpreter until it can be raised.
  std::optional<pybind11::error_already_set> error_;
};

/// Runs `work` on a thread of its own with the GIL released, while this (Python's) thread checks
/// for signals every `interval_s`: PyErr_CheckSignals runs handlers only in the main thread, and
/// `work` may itself run on a pool of threads (the evaluator's). When a handler raises
/// (KeyboardInterrupt), `stop()` is called, `work` is waited for, and the exception is raised;
/// an exception thrown by `work` is raised here too.
void run_interruptible(const std::function<void()>& work, const std::function<void()>& stop, double interval_s = 0.1);

}  // namespace grainfit::python
