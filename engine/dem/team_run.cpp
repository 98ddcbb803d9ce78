// System::run: steps in one parallel region per stretch (run_team), with the thread governor
// choosing the thread count between stretches.
#include <omp.h>

#include <atomic>
#include <chrono>
#include <exception>

#include "dem/system.hpp"

namespace granary::dem {

long long System::run_team(long long steps, bool governed) {
    using Clock = std::chrono::steady_clock;
    long long done = 0;
    bool rebuild_due = false, stop = false;
    std::atomic<bool> moved{false};
    auto step_start = Clock::now();
    auto step_ended = [&] {
        ++done;
        if (!governed) return;
        const auto now = Clock::now();
        governor_.step_took(std::chrono::duration<double>(now - step_start).count());
        step_start = now;
    };
    // The serial parts (hooks among them) run on thread 0. An exception there must not leave
    // the region (that would terminate the program): it ends the region and is rethrown after.
    std::exception_ptr failure;
    auto serially = [&](auto&& part) {
        try {
            part();
        } catch (...) {
            failure = std::current_exception();
            stop = true;
        }
    };
    auto end_step = [&] {
        finish_forces(true);
        step_ended();
    };
    auto threads_change = [&] { return governed && governor_.threads() != active_threads_; };
    const bool fuse = clumps.empty();
    bool drift_fused = false;  // the last force pass drifted the step after it too
    prepare_drift();
#pragma omp parallel num_threads(active_threads_)
    {
#pragma omp single
        team_barrier_.reset(omp_get_num_threads());
        const int t = omp_get_thread_num(), threads = omp_get_num_threads();
        if (drift_pass(t, threads)) moved.store(true, std::memory_order_relaxed);
        for (;;) {  // a drift is done (by drift_pass, or fused into the last force pass)
            team_barrier_.wait();
            if (t == 0)
                serially([&] {
                    if (drift_fused) end_step();
                    rebuild_due = finish_drift(moved.load(std::memory_order_relaxed)) || rebuild_pending_;
                    if (rebuild_due) return;
                    prepare_forces();
                    moved.store(false, std::memory_order_relaxed);
                    drift_fused = fuse && done + 1 < steps && !threads_change();
                    if (drift_fused) drift_hooks_before();
                });
            team_barrier_.wait();
            if (stop || rebuild_due) break;
            if (force_pass(true, drift_fused, t, threads)) moved.store(true, std::memory_order_relaxed);
            if (drift_fused) continue;
            team_barrier_.wait();
            if (t == 0)
                serially([&] {
                    end_step();
                    stop = done == steps || threads_change();
                    if (!stop) prepare_drift();
                });
            team_barrier_.wait();
            if (stop) break;
            if (drift_pass(t, threads)) moved.store(true, std::memory_order_relaxed);
        }
    }
    if (failure) std::rethrow_exception(failure);
    if (rebuild_due) {  // out of the region: the rebuild's passes have parallel regions of their own
        rebuild();
        compute_forces(true);
        step_ended();
    }
    return done;
}

void System::run(long long steps) {
    const bool governed = settings_.adapt_threads && settings_.threads > 1;
    for (long long s = 0; s < steps;) {
        if (governed && governor_.threads() != active_threads_) use_threads(governor_.threads());
        if (!rebuild_pending_ && forces_current_ && !omp_in_parallel()) {
            s += run_team(steps - s, governed);
            continue;
        }
        const auto start = std::chrono::steady_clock::now();
        step();
        ++s;
        if (governed) governor_.step_took(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
}

}  // namespace granary::dem
