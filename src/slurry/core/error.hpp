#pragma once
// Errors that reach the user. InputError is bad input (exit status 2): it names the key, the
// value given and what would be accepted, so the message alone tells the user what to fix.
#include <stdexcept>
#include <string>

namespace slurry {

class InputError : public std::runtime_error {
 public:
  InputError(std::string key, std::string value, std::string allowed)
      : std::runtime_error(key + " = " + value + ": " + allowed),
        key_(std::move(key)), value_(std::move(value)), allowed_(std::move(allowed)) {}
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }
  const std::string& allowed() const { return allowed_; }

 private:
  std::string key_, value_, allowed_;
};

// A run that cannot go on (e.g. a NaN appeared, a checkpoint cannot be written): exit status 3.
// (A damaged or mismatched checkpoint given to --restart is bad input: InputError.)
class RuntimeFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A run stopped cleanly before its end, with a checkpoint to continue from (--restart): by
// SIGINT or SIGTERM (exit status 128 + the signal: 130, 143) or by --stop-after-steps (143).
class RunInterrupted : public std::runtime_error {
 public:
  RunInterrupted(const std::string& message, int exit_status) : std::runtime_error(message), status_(exit_status) {}
  int exit_status() const { return status_; }

 private:
  int status_;
};
inline constexpr int kStopAfterStepsStatus = 143;  // as SIGTERM

}  // namespace slurry
