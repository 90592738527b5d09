#pragma once
// The step's phase timer (StepTimers): seconds since t, and t moved to now.
#include <chrono>

namespace slurry {

using StepClock = std::chrono::steady_clock;

inline double lap(StepClock::time_point& t) {
  const auto now = StepClock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

}  // namespace slurry
