// Errors at the library's boundary. Input errors are one line:
// "FILE: KEY: what is wrong" (the CLI exits 2); solver errors (SolverError,
// integrator.hpp) say when and why a run stopped (exit 3).
#pragma once

#include <stdexcept>
#include <string>

namespace trackride {

/// Thrown by a long computation (a trajectory build, a random road's
/// generation) once the stop flag it was given is set: a signal asked the
/// program to stop.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(int signal) : std::runtime_error("interrupted"), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& key, const std::string& problem)
      : std::runtime_error(file + ": " + (key.empty() ? "" : key + ": ") + problem) {}
};

}  // namespace trackride
