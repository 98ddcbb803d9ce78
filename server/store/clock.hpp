#pragma once
// Wall-clock time as the queue stores it: Unix seconds (double, UTC), and the clocks the queue
// reads (injectable, so that tests can step the wall clock).
#include <optional>
#include <string>

namespace granary::server {

double now_unix();
std::string iso8601(double unix_seconds);                 // "2024-05-01T12:00:00.123Z"
std::optional<std::string> iso8601(std::optional<double> unix_seconds);

// What the queue reads: the wall clock (stored times, leases), a monotonic clock shared by the
// processes of one machine (to tell a wall-clock step from elapsed time), the boot it counts
// from, and a source of uniform random numbers in [0, 1) for retry jitter.
class Clock {
public:
    virtual ~Clock() = default;
    virtual double wall_s() const = 0;
    virtual double monotonic_s() const = 0;
    virtual std::string boot_id() const = 0;
    virtual double uniform() const = 0;
};

// CLOCK_REALTIME, CLOCK_MONOTONIC (system-wide on Linux), /proc/sys/kernel/random/boot_id.
const Clock& system_clock();

}  // namespace granary::server
