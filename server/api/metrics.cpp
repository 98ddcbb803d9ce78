#include "api/metrics.hpp"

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

        // One sample per state (0 when none), from "SELECT state, COUNT(*) ... GROUP BY state".
        auto by_state = [&](const char* name, const char* help, const char* type, const char* sql,
                            std::initializer_list<const char*> states) {
            std::map<std::string, long long> n;
            for (const char* state : states) n[state] = 0;
            Statement s = store.prepare(sql);
            while (s.step()) n[s.text(0)] = s.integer(1);
            out << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n";
            for (const auto& [state, count] : n) out << name << "{state=\"" << state << "\"} " << count << "\n";
        };
        by_state("granary_jobs", "Jobs in the queue by state.", "gauge", "SELECT state, COUNT(*) FROM jobs GROUP BY state",
                 {"queued", "running", "done", "failed", "cancelled"});
        by_state("granary_attempts_total", "Attempts by how they ended.", "counter",
                 "SELECT state, COUNT(*) FROM attempts GROUP BY state",
                 {"running", "succeeded", "failed", "interrupted", "lease_expired", "cancelled"});
        by_state("granary_diagnoses", "Diagnoses by status.", "gauge", "SELECT status, COUNT(*) FROM diagnoses GROUP BY status",
                 {"queued", "running", "done", "failed", "cancelled"});

        out << "# HELP granary_jobs_done_total Jobs finished with a result.\n"
               "# TYPE granary_jobs_done_total counter\n"
            << "granary_jobs_done_total " << scalar("SELECT COUNT(*) FROM results") << "\n";
        // A lost lease is the worker's loss, not the job's (jobs.failures and jobs.lost_attempts
        // count them apart): the attempts table, which a retry does not reset, counts both.
        out << "# HELP granary_job_failures_total Attempts that failed (an error reported by the worker).\n"
               "# TYPE granary_job_failures_total counter\n"
            << "granary_job_failures_total " << scalar("SELECT COUNT(*) FROM attempts WHERE state = 'failed'") << "\n";
        out << "# HELP granary_job_lost_attempts_total Attempts whose lease expired (worker lost or unreachable).\n"
               "# TYPE granary_job_lost_attempts_total counter\n"
            << "granary_job_lost_attempts_total "
            << scalar("SELECT COUNT(*) FROM attempts WHERE state = 'lease_expired'") << "\n";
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
