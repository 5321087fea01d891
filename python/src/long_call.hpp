// python/src/long_call.hpp - long calls (runs, sweeps, the servo loop) without the GIL and with
// Ctrl-C.
//
// runLongCall(f) runs f(interrupt) on a worker thread with the GIL released, while the calling
// (main) thread waits and, every 20 ms, takes the GIL and lets Python handle pending signals
// (PyErr_CheckSignals). A Ctrl-C (KeyboardInterrupt, or any exception a Python signal handler
// raises) sets the interrupt flag that the library's loops poll: the run ends at its next cycle
// with status Interrupted, as in the command line, and runLongCall returns normally with
// `interrupted` set and the Python exception kept in `signal_error`; the caller decides what to
// raise (vservo.Interrupted, a KeyboardInterrupt carrying the result).
//
// Python callbacks (a Robot or CameraSource written in Python) run on the worker thread and take
// the GIL themselves. An exception they raise is kept in the call's context (callbackContext()),
// the interrupt flag is set so that the loop stops (the robot's stop() is called), and the
// caller re-raises it after the run.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "common.hpp"

namespace vservo::python {

struct CallbackContext {
  std::atomic<bool>* interrupt = nullptr;
  std::optional<py::error_already_set> error;  ///< the first exception of a Python callback (GIL held to touch it)
  /// Keeps the exception being handled (GIL held) and stops the run.
  void fail(py::error_already_set& e) {
    if (!error) error.emplace(std::move(e));
    if (interrupt) interrupt->store(true);
  }
};

/// The context of the long call running on this thread (null outside one).
CallbackContext*& callbackContext();

template <typename R>
struct LongCallResult {
  R value{};
  bool interrupted = false;                        ///< a signal handler raised (Ctrl-C)
  std::optional<py::error_already_set> signal_error;  ///< what it raised
  std::optional<py::error_already_set> callback_error;  ///< what a Python callback raised
};

template <typename R, typename F>
LongCallResult<R> runLongCall(F&& f) {
  LongCallResult<R> out;
  std::atomic<bool> interrupt{false};
  CallbackContext ctx;
  ctx.interrupt = &interrupt;
  std::exception_ptr failure;
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      callbackContext() = &ctx;
      {
        // One Python thread state for the whole call: the callbacks' gil_scoped_acquire then
        // reuse it instead of creating and destroying one per call into Python.
        py::gil_scoped_acquire keep_thread_state;
        py::gil_scoped_release run_without_gil;
        try {
          out.value = f(&interrupt);
        } catch (...) {
          failure = std::current_exception();
        }
      }
      callbackContext() = nullptr;
      std::lock_guard<std::mutex> lock(mu);
      done = true;
      cv.notify_all();
    });
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mu);
        if (cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return done; })) break;
      }
      if (!out.interrupted) {
        py::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) {
          out.signal_error.emplace();  // fetches the pending exception
          out.interrupted = true;
          interrupt.store(true);
        }
      }
    }
    worker.join();
  }
  if (ctx.error) out.callback_error = std::move(ctx.error);
  if (failure) std::rethrow_exception(failure);
  return out;
}

/// Raises vservo.Interrupted (a KeyboardInterrupt) with `result` attached, from the signal
/// handler's exception.
[[noreturn]] void raiseInterrupted(py::error_already_set& signal_error, py::object result);

}  // namespace vservo::python
