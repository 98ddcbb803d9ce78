#pragma once
// Diagnoses as a service (POST /api/studies/{id}/diagnose, GET /api/diagnoses/{id}):
//  - DiagnosisCatalog: submission (the options read and checked by the engine's options table,
//    diagnosis::options_from_json, and the case split checked against the study and its
//    measured data, diagnosis::split_cases: a bad option is a 400 naming it, not a failed diagnosis),
//    status with progress, the report as JSON and text, cancellation.
//  - DiagnosisOrchestrator: drives open diagnoses with diagnosis::diagnose. Its runner puts every
//    case of a batch into the job queue as a job of the study (diagnosis_id set), keyed by
//    SHA-256(diagnosis id, case JSON), waits for the workers and returns the results in order;
//    a case run before under the same engine build, by any diagnosis, is taken from the run
//    cache (store/run_cache.hpp) instead, and the report counts those in runs_reused;
//    a failed or cancelled job comes back as a failed result (no segregation samples, invalid
//    flow fit), as the runner contract of diagnosis/diagnosis.hpp says. The orchestrator holds a
//    lease on the diagnosis, renewed while it waits; after a stop (lease released) or a crash
//    (lease expired) any orchestrator takes the diagnosis up again and runs diagnose() from the
//    start: the engine's diagnosis is deterministic given its results, so it re-submits the
//    same cases, whose finished jobs are found by key and not run again.
// granary-server runs one orchestrator in a background thread; `granary diagnose --db` runs one
// in-process next to an in-process worker.
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "store/queue.hpp"
#include "diagnosis/diagnosis.hpp"
#include "silo/engine_identity.hpp"
#include "store/store.hpp"
#include "jobs/worker.hpp"

namespace granary::server {

class DiagnosisCatalog {
public:
    explicit DiagnosisCatalog(Store& store) : store_(store) {}

    // Queues a diagnosis of the study against its latest measured data:
    // <diagnosis> + "created" (false when the idempotency key was seen before with the same
    // request). Throws ServiceError: bad_request (options), not_found (study), conflict (no
    // measured data, key reused for another request).
    nlohmann::json submit(std::int64_t study_id, const nlohmann::json& options,
                          const std::optional<std::string>& idempotency_key);
    // {"id", "study_id", "measured_id", "measured_version", "status", "progress": {"stage",
    //  "message", "runs_done", "runs_planned", "fraction"}, "options", "verdict", "causes",
    //  "error", "resumes", "jobs": {state: n}, times, "report": <report JSON> or null}
    nlohmann::json diagnosis(std::int64_t id, bool with_report = true);
    nlohmann::json list(std::int64_t study_id);   // {"diagnoses": [<diagnosis without report>...]}
    std::string report_text(std::int64_t id);     // conflict until done
    // Cancels a queued or running diagnosis and its unfinished runs; conflict when it has ended.
    nlohmann::json cancel(std::int64_t id);

private:
    Store& store_;
};

struct OrchestratorOptions {
    QueueConfig queue;            // max_failures of the runs; lease_s: the orchestrator's lease
    double poll_s = 0.25;         // how often the runner looks at its jobs and the loop for work
    std::function<void(const std::string&)> log;   // one line per event; default: stderr
    // The identity the run cache (store/run_cache.hpp) is keyed by: this build's.
    std::string engine_build = silo::engine_build_identity();
};

class DiagnosisOrchestrator {
public:
    DiagnosisOrchestrator(std::string db_path, OrchestratorOptions options);

    // Takes up the oldest open diagnosis (or only `only`) whose lease is free and drives it
    // until it ends or `stop` is set (then its lease is released and it stays running). False
    // when there was none to take.
    bool run_one(const std::atomic<bool>& stop, std::optional<std::int64_t> only = std::nullopt);
    // run_one until stop, polling every poll_s when there is nothing to do.
    void run(const std::atomic<bool>& stop);

private:
    class Drive;
    void log(const std::string& line) const;
    // What the leases are read with: options_.queue.clock, or the system's.
    const Clock& clock() const { return options_.queue.clock ? *options_.queue.clock : system_clock(); }

    std::string db_path_;
    OrchestratorOptions options_;
    std::string owner_;
};

// The embedded mode (granary diagnose --db): an orchestrator drives diagnosis_id while a worker
// in this process runs that diagnosis's jobs from the database file with `runner`, until the
// diagnosis ends or `stop` is set (the running job is checkpointed and released, the diagnosis
// stays resumable). Returns false when stopped. `log` gets one line per event.
bool run_diagnosis_here(const std::string& db, std::int64_t study_id, std::int64_t diagnosis_id,
                        const CaseRunner& runner, const QueueConfig& queue, const std::atomic<bool>& stop,
                        const std::function<void(const std::string&)>& log, const WorkerOptions& worker_options = {});

}  // namespace granary::server
