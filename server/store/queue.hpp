#pragma once
// The job queue: atomic claims under a lease, heartbeats, and the only three ways an attempt
// ends (complete, fail, release). Every call is one IMMEDIATE transaction, so several worker
// processes can share one database file. A stale attempt (its lease expired and the job was
// reclaimed, or the job was cancelled) can change nothing.
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "store/clock.hpp"
#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"
#include "store/store.hpp"

namespace granary::server {

struct QueueConfig {
    double lease_s = 30.0;              // an attempt without a heartbeat for this long is lost
    int max_failures = 3;               // failed attempts before a job is failed for good
    // Lost attempts (lease expired: the worker was killed, starved or cut off) are not the job's
    // fault; they count apart, against this larger limit, which only stops a job that takes
    // down every worker that runs it.
    int max_lost_attempts = 10;
    double retry_backoff_s = 5.0;       // delay before the first retry; doubles per failure
    double retry_backoff_max_s = 300.0;
    // Each delay is drawn from [1 - retry_jitter, 1] x its nominal value, so that jobs failed
    // together by one outage do not all come back at the same instant. At most 0.5, so that
    // each delay is still at least the previous one's nominal value.
    double retry_jitter = 0.5;
    const Clock* clock = nullptr;       // nullptr: system_clock()
};

struct WorkerIdentity {
    std::string worker_id;              // unique per worker process
    std::string host;
    std::string engine_version;         // git hash of the worker's build
};

struct Claim {
    std::int64_t job_id = 0;
    std::int64_t study_id = 0;
    std::int64_t attempt_id = 0;
    int attempt_number = 0;
    std::string lease_token;            // proves the lease in every later call
    double lease_s = 0.0;
    nlohmann::json case_json;           // silo::case_to_json of the case to run
    std::string checkpoint_name;        // file name inside the worker's checkpoint directory
};

struct ProgressReport {
    std::string phase;
    double fraction_done = 0.0;
    double simulated_time_s = 0.0;
    long long particles_inside = 0;
    std::optional<double> eta_s;
    bool resumed_from_checkpoint = false;
};

// A job's ParaView series as the worker hands it over (server/jobs/ustar.hpp archive of CASE_rN/).
// `content` may be empty when it was too large to send: size_bytes and sha256 still say what it was.
struct VtkArchive {
    std::string content;
    std::string sha256;                 // of the archive, hex
    std::uint64_t size_bytes = 0;
    int snapshots = 0;                  // particles_NNNNN.vtp files in it
};
// Above this a series is not kept (ApiConfig::max_vtk_bytes for a server; this for --db workers).
inline constexpr std::uint64_t kDefaultMaxVtkBytes = 48ull << 20;

// Whether a call made with a lease token took effect.
struct LeaseOutcome {
    bool held = false;
    std::string reason;                 // why not, when !held
    std::string job_state;              // the job's state after the call
};

// The wall-clock time for the caller's write transaction on store. Every lease in it (jobs'
// and diagnosis orchestrators') and every back-off is first shifted by any wall-clock step
// since the last such transaction on this machine (the queue_clock table), so that no lease
// expires, or outlives its length, because the wall clock was stepped.
double lease_clock_now(Store& store, const Clock& clock);

class JobQueue {
public:
    explicit JobQueue(Store& store, QueueConfig config = {}) : store_(store), config_(config) {}

    // Takes the oldest claimable job (optionally of one study, or one diagnosis's runs) under a new lease.
    std::optional<Claim> claim(const WorkerIdentity& who, std::optional<std::int64_t> study_id = std::nullopt,
                               std::optional<std::int64_t> diagnosis_id = std::nullopt);
    // Jobs queued or running (optionally of one study): 0 means the queue is drained.
    int unfinished(std::optional<std::int64_t> study_id = std::nullopt);
    // Renews the lease and records progress.
    LeaseOutcome heartbeat(const std::string& lease_token, const std::optional<ProgressReport>& progress);
    // Stores the result and marks the job done, in one transaction.
    LeaseOutcome complete(const std::string& lease_token, const silo::SiloResult& result);
    // Keeps the job's VTK series for the attempt that holds the lease, replacing an earlier
    // attempt's. Over max_bytes only its size is kept, with the refusal (out.reason); the job
    // is unaffected either way. Throws ServiceError (bad_request, field "sha256") when the
    // content does not match its hash or declared size.
    LeaseOutcome store_vtk(const std::string& lease_token, const VtkArchive& archive, std::uint64_t max_bytes,
                           bool* kept = nullptr);
    // Records a failure: retried after a back-off, or failed for good when deterministic or
    // out of retries.
    LeaseOutcome fail(const std::string& lease_token, const std::string& error, bool deterministic);
    // Gives the job back without counting a failure (the worker is shutting down).
    LeaseOutcome release(const std::string& lease_token);
    // Requeues jobs whose lease has expired (counted as lost attempts; failed once
    // max_lost_attempts are lost); returns how many.
    int requeue_expired();

    // User actions. Throw ServiceError (not_found, conflict).
    std::string cancel_job(std::int64_t job_id);          // returns the new state
    std::string retry_job(std::int64_t job_id);
    int cancel_study(std::int64_t study_id);               // returns jobs changed
    int retry_study(std::int64_t study_id);
    int cancel_diagnosis_jobs(std::int64_t diagnosis_id);  // its queued and running runs; returns how many

    // Inserts a queued job for case c; call inside the caller's write transaction. A study's
    // case has its case_index; a diagnosis run (diagnosis_id and run_key set, case_index
    // nullopt) is stored with case_index -id. When a job with that run_key exists already,
    // nothing is inserted. Returns the job's id (the existing one for a known run_key).
    static std::int64_t enqueue(Store& store, std::int64_t study_id, std::optional<std::int64_t> case_index,
                                const silo::SiloCase& c, int max_failures, double now,
                                std::optional<std::int64_t> diagnosis_id = std::nullopt,
                                const std::optional<std::string>& run_key = std::nullopt);

    const QueueConfig& config() const { return config_; }

private:
    struct HeldJob {
        std::int64_t job_id, attempt_id;
        int failures, max_failures;
    };
    std::optional<HeldJob> find_held(const std::string& lease_token);
    LeaseOutcome lost(const std::string& lease_token);
    int requeue_expired_in_transaction(double now);
    void cancel_in_transaction(std::int64_t job_id, const std::string& state, std::optional<std::int64_t> attempt,
                               double now);
    void requeue_in_transaction(std::int64_t job_id, double now);
    int cancel_open_jobs(const std::string& where, std::int64_t id);   // in the caller's transaction
    double backoff_after(int failures) const;
    const std::string& instance_id();
    const Clock& clock() const { return config_.clock ? *config_.clock : system_clock(); }
    // The wall-clock time for this transaction; first shifts every lease and back-off by any
    // wall-clock step since the last queue transaction on this machine (see queue_clock).
    double now_in_transaction();

    Store& store_;
    QueueConfig config_;
    std::string instance_id_;
};

}  // namespace granary::server
