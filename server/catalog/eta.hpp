#pragma once
// Time left for a study, from what its jobs report: each running job's own ETA (or its
// elapsed time over its fraction done), queued jobs at the mean duration seen so far, shared
// among the workers currently on the study.
#include <optional>
#include <vector>

namespace granary::server {

struct RunningJob {
    double fraction_done = 0.0;
    std::optional<double> eta_s;       // the engine's estimate, if any
    double elapsed_s = 0.0;            // since the attempt started
};

std::optional<double> estimate_eta_s(const std::vector<RunningJob>& running, int queued,
                                     std::optional<double> mean_done_duration_s, int active_workers);

}  // namespace granary::server
