#include "metrics.hpp"

#include <map>
#include <sstream>

namespace granary::server {

std::string prometheus_metrics(Store& store) {
    return store.read([&] {
        std::ostringstream out;
        auto scalar = [&](const char* sql) {
            Statement s = store.prepare(sql);
            s.step();
            return s.integer(0);
        };

        std::map<std::string, long long> jobs{{"queued", 0}, {"running", 0}, {"done", 0}, {"failed", 0}, {"cancelled", 0}};
        Statement by_state = store.prepare("SELECT state, COUNT(*) FROM jobs GROUP BY state");
        while (by_state.step()) jobs[by_state.text(0)] = by_state.integer(1);
        out << "# HELP granary_jobs Jobs in the queue by state.\n# TYPE granary_jobs gauge\n";
        for (const auto& [state, n] : jobs) out << "granary_jobs{state=\"" << state << "\"} " << n << "\n";

        std::map<std::string, long long> attempts{{"running", 0},     {"succeeded", 0},     {"failed", 0},
                                                  {"interrupted", 0}, {"lease_expired", 0}, {"cancelled", 0}};
        Statement by_outcome = store.prepare("SELECT state, COUNT(*) FROM attempts GROUP BY state");
        while (by_outcome.step()) attempts[by_outcome.text(0)] = by_outcome.integer(1);
        out << "# HELP granary_attempts_total Attempts by how they ended.\n# TYPE granary_attempts_total counter\n";
        for (const auto& [state, n] : attempts)
            out << "granary_attempts_total{state=\"" << state << "\"} " << n << "\n";

        out << "# HELP granary_jobs_done_total Jobs finished with a result.\n"
               "# TYPE granary_jobs_done_total counter\n"
            << "granary_jobs_done_total " << scalar("SELECT COUNT(*) FROM results") << "\n";
        out << "# HELP granary_job_failures_total Attempts that failed or lost their lease.\n"
               "# TYPE granary_job_failures_total counter\n"
            << "granary_job_failures_total "
            << scalar("SELECT COUNT(*) FROM attempts WHERE state IN ('failed', 'lease_expired')") << "\n";
        out << "# HELP granary_workers_busy Distinct workers holding a lease.\n# TYPE granary_workers_busy gauge\n"
            << "granary_workers_busy "
            << scalar("SELECT COUNT(DISTINCT a.worker_id) FROM jobs j JOIN attempts a ON a.id = j.current_attempt_id"
                      " WHERE j.state = 'running'")
            << "\n";
        out << "# HELP granary_studies Studies submitted.\n# TYPE granary_studies gauge\n"
            << "granary_studies " << scalar("SELECT COUNT(*) FROM studies") << "\n";
        return out.str();
    });
}

}  // namespace granary::server
