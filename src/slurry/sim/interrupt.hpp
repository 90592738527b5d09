#pragma once
// SIGINT and SIGTERM during a run: the handler only records the signal; the run loop looks at
// it after each step, writes a checkpoint and the partial outputs and stops cleanly
// (README: exit status 128 + signal, 130 for SIGINT, 143 for SIGTERM). The handlers are one-shot
// (SA_RESETHAND): a second signal while the checkpoint is being written stops at once.
#include <string>

namespace slurry {

// Installs the handlers for its lifetime and restores the previous ones afterwards.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

// The signal received since the guard was installed (SIGINT or SIGTERM), or 0.
int interrupt_signal();
std::string signal_name(int signo);  // "SIGINT", "SIGTERM"

}  // namespace slurry
