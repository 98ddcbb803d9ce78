#pragma once
// Chooses, step by step, how many OpenMP threads a System uses: the requested count, or one
// thread when that is faster. On a machine shared with other work, threads that wait at the
// step's barriers for a descheduled sibling can make two threads twenty times slower than one;
// results do not depend on the thread count (force lanes, see system.hpp), so switching is free
// for the physics.
//
// The cycle: `kProbeSteps` steps timed at the requested count, `kProbeSteps` at one thread, then
// the faster count for a hold of steps. A hold that confirms the previous choice doubles (up to
// kMaxHoldSteps); a changed choice starts again from kMinHoldSteps.
#include <algorithm>

namespace granary::dem {

class ThreadGovernor {
public:
    explicit ThreadGovernor(int requested_threads) : requested_(std::max(1, requested_threads)) {}

    int requested() const { return requested_; }
    // The thread count for the next step.
    int threads() const {
        if (requested_ == 1) return 1;
        switch (phase_) {
            case Phase::probe_requested: return requested_;
            case Phase::probe_one: return 1;
            case Phase::hold: return chosen_;
        }
        return requested_;
    }
    // Wall seconds the step just taken needed.
    void step_took(double seconds) {
        if (requested_ == 1) return;
        ++steps_in_phase_;
        switch (phase_) {
            case Phase::probe_requested:
                time_requested_ += seconds;
                if (steps_in_phase_ >= kProbeSteps) next(Phase::probe_one);
                break;
            case Phase::probe_one:
                time_one_ += seconds;
                if (steps_in_phase_ >= kProbeSteps) decide();
                break;
            case Phase::hold:
                if (steps_in_phase_ >= hold_) next(Phase::probe_requested);
                break;
        }
    }

    static constexpr int kProbeSteps = 50;
    static constexpr long long kMinHoldSteps = 1000, kMaxHoldSteps = 32000;

private:
    enum class Phase { probe_requested, probe_one, hold };

    void next(Phase p) {
        phase_ = p;
        steps_in_phase_ = 0;
    }
    void decide() {
        const int choice = time_one_ < time_requested_ ? 1 : requested_;
        hold_ = choice == chosen_ ? std::min(2 * hold_, kMaxHoldSteps) : kMinHoldSteps;
        chosen_ = choice;
        time_requested_ = time_one_ = 0.0;
        next(Phase::hold);
    }

    int requested_;
    int chosen_ = requested_;
    Phase phase_ = Phase::probe_requested;
    long long steps_in_phase_ = 0;
    long long hold_ = kMinHoldSteps / 2;   // doubled by the first confirmation
    double time_requested_ = 0.0, time_one_ = 0.0;
};

}  // namespace granary::dem
