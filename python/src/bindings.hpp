#pragma once
// Shared pieces of the Python bindings: keyword arguments into an engine's
// Params, numpy views of engine memory, and Ctrl-C during long calls.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <csignal>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

namespace granular::python {

namespace py = pybind11;

void bind_theory(py::module_ m);
void bind_dsmc(py::module_ m);
void bind_md(py::module_ m);
void bind_stats(py::module_ m);

/// Reads keyword arguments into a Params struct: each known key is converted
/// to its field's type (a wrong type raises TypeError, as Python does); a key
/// that names no field raises TypeError naming it and the accepted keys.
class Kwargs {
 public:
  explicit Kwargs(const py::kwargs& kw) : kw_(kw) {}
  template <class T>
  Kwargs& field(const char* key, T& target) {
    known_.insert(key);
    if (kw_.contains(key)) target = kw_[key].cast<T>();
    return *this;
  }
  /// A string-valued key parsed by `parse` (which throws ValueError-mapped
  /// std::invalid_argument for a bad name).
  template <class T, class Parse>
  Kwargs& choice(const char* key, T& target, Parse parse) {
    known_.insert(key);
    if (kw_.contains(key)) target = parse(kw_[key].cast<std::string>());
    return *this;
  }
  /// Throws TypeError for any key not declared above.
  void finish(const char* what) const {
    for (auto item : kw_) {
      const auto key = item.first.cast<std::string>();
      if (!known_.count(key)) {
        std::string keys;
        for (const auto& k : known_) keys += (keys.empty() ? "" : ", ") + k;
        throw py::type_error(std::string(what) + "() got an unexpected keyword argument '" + key +
                             "' (accepted: " + keys + ")");
      }
    }
  }

 private:
  const py::kwargs& kw_;
  std::set<std::string> known_;
};

/// A read-only (count, 3) float64 array over engine memory: row i starts at
/// first + i * stride doubles, the three components are adjacent. `owner`
/// keeps the engine alive while the array exists (no copy is made).
inline py::array_t<double> view3(const double* first, std::size_t count, std::size_t stride,
                                 py::handle owner) {
  py::array_t<double> a({count, std::size_t(3)},
                        {static_cast<py::ssize_t>(stride * sizeof(double)), py::ssize_t(sizeof(double))},
                        first, owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

/// While alive, SIGINT sets `flag` instead of reaching Python's handler (which
/// cannot run while a long call holds no GIL); the previous handler is put
/// back on destruction. raise_if_interrupted() then raises KeyboardInterrupt.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  static const volatile std::sig_atomic_t* flag() noexcept;
  static bool interrupted() noexcept;
  /// Restores the handler first, then raises KeyboardInterrupt if SIGINT came.
  void raise_if_interrupted();

 private:
  struct sigaction previous_ {};
  bool installed_ = false;
};

}  // namespace granular::python
