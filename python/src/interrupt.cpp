#include "interrupt.hpp"

#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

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

void run_interruptible(const std::function<void()>& work, const std::function<void()>& stop, double interval_s) {
  std::exception_ptr failure;
  std::optional<pybind11::error_already_set> interrupted;
  {
    pybind11::gil_scoped_release nogil;
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    std::thread worker([&] {
      try {
        work();
      } catch (...) {
        failure = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      done = true;
      cv.notify_one();
    });
    const auto interval = std::chrono::duration<double>(interval_s);
    std::unique_lock<std::mutex> lock(m);
    while (!cv.wait_for(lock, interval, [&] { return done; })) {
      lock.unlock();
      bool raised = false;
      {
        pybind11::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          interrupted.emplace();  // fetches (and clears) the handler's exception
          raised = true;
        }
      }
      if (raised) stop();
      lock.lock();
      if (raised) {
        cv.wait(lock, [&] { return done; });
        break;
      }
    }
    lock.unlock();
    worker.join();
  }
  if (interrupted) throw std::move(*interrupted);
  if (failure) std::rethrow_exception(failure);
}

}  // namespace grainfit::python
