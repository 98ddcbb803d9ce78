#include "catalog/eta.hpp"

#include <algorithm>

namespace granary::server {

std::optional<double> estimate_eta_s(const std::vector<RunningJob>& running, int queued,
                                     std::optional<double> mean_done_duration_s, int active_workers) {
    if (running.empty() && queued == 0) return 0.0;
    // A job's full duration: measured on finished jobs, else extrapolated from running ones.
    std::optional<double> duration = mean_done_duration_s;
    if (!duration) {
        double sum = 0.0;
        int n = 0;
        for (const auto& r : running)
            if (r.fraction_done >= 0.05) {
                sum += r.elapsed_s / r.fraction_done;
                ++n;
            }
        if (n > 0) duration = sum / n;
    }
    double work = 0.0;
    for (const auto& r : running) {
        if (r.eta_s && *r.eta_s >= 0)
            work += *r.eta_s;
        else if (duration)
            work += std::max(0.0, *duration * (1.0 - r.fraction_done));
        else
            return std::nullopt;
    }
    if (queued > 0) {
        if (!duration) return std::nullopt;
        work += queued * *duration;
    }
    return work / std::max(1, active_workers);
}

}  // namespace granary::server
