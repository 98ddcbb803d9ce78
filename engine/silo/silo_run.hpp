#pragma once
// Runs one silo case through its phases: fill (stopper in), settle, discharge.
#include <atomic>
#include <functional>
#include <string>

#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"

namespace granary::silo {

struct RunProgress {
    std::string phase;              // "fill", "settle", "discharge", "done"
    double fraction_done = 0.0;     // 0..1 over the whole run (estimate)
    double simulated_time_s = 0.0;
    long long particles_inside = 0; // above the outlet (not yet counted out)
    long long particles_simulated = 0;  // in the system: also those falling below the outlet
    double discharge_time_s = 0.0;  // simulated seconds since the stopper went (0 before)
    double eta_s = -1.0;            // wall seconds left, -1 unknown
};

struct RunHooks {
    std::function<void(const RunProgress&)> on_progress;   // called about every progress_every_s wall s
    double progress_every_s = 2.0;
    std::string checkpoint_path;    // empty: no checkpoints; else written here and resumed from
    double checkpoint_every_s = 60.0;  // wall seconds between checkpoints
    const std::atomic<bool>* stop_requested = nullptr;  // set: checkpoint and throw RunInterrupted
    // With run.vtk_interval_s > 0: ParaView snapshots go here (silo/snapshot_series.hpp); empty:
    // none, whatever the case says (the caller decides where files may go).
    std::string snapshot_dir;
};

struct RunInterrupted : std::runtime_error {
    RunInterrupted() : std::runtime_error("run interrupted; state checkpointed") {}
};

SiloResult run_silo_case(const SiloCase& c, const RunHooks& hooks = {});

}  // namespace granary::silo
