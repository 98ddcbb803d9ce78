#pragma once
// SIGINT/SIGTERM handling without async-signal-unsafe code: construct before starting other
// threads (they inherit the blocked mask); a dedicated thread sigwait()s and calls on_stop.
// A second signal exits at once.
#include <functional>
#include <thread>

namespace granary::server {

class StopSignals {
public:
    explicit StopSignals(std::function<void()> on_stop);
    ~StopSignals();
    StopSignals(const StopSignals&) = delete;
    StopSignals& operator=(const StopSignals&) = delete;

private:
    std::function<void()> on_stop_;
    std::thread thread_;
};

}  // namespace granary::server
