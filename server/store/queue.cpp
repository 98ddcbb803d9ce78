#include "store/queue.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "store/clock.hpp"
#include "common/digest.hpp"
#include "common/errors.hpp"
#include "store/result_store.hpp"
#include "silo/case_json.hpp"
#include "silo/study.hpp"
#include "common/text_clip.hpp"

namespace granary::server {

namespace {

constexpr double kClockStepTolerance_s = 1.0;   // smaller differences are read jitter, not a step

double finite_or(double x, double fallback) { return std::isfinite(x) ? x : fallback; }

// A user's retry: back in the queue with a clean slate (the attempts keep the history).
constexpr const char* kRequeueForRetry =
    "UPDATE jobs SET state = 'queued', failures = 0, lost_attempts = 0, not_before = 0, last_error = NULL, error_kind = NULL,"
    " finished_at = NULL, updated_at = ?1 WHERE state IN ('failed', 'cancelled') AND ";

}  // namespace

const std::string& JobQueue::instance_id() {
    if (instance_id_.empty()) instance_id_ = store_.instance_id();
    return instance_id_;
}

double JobQueue::backoff_after(int failures) const {
    double nominal = std::min(config_.retry_backoff_s * std::pow(2.0, std::max(0, failures - 1)),
                              config_.retry_backoff_max_s);
    double jitter = std::clamp(config_.retry_jitter, 0.0, 0.5);
    return nominal * (1.0 - jitter * clock().uniform());
}

double JobQueue::now_in_transaction() { return lease_clock_now(store_, clock()); }

double lease_clock_now(Store& store, const Clock& c) {
    const double wall = c.wall_s(), monotonic = c.monotonic_s();
    const std::string boot = c.boot_id();
    Statement last = store.prepare("SELECT wall_s, monotonic_s, boot_id FROM queue_clock WHERE id = 1");
    bool same_boot = last.step() && last.text(2) == boot && monotonic >= last.real(1);
    if (same_boot) {
        // Both clocks advance together (NTP slews both); a difference is a step of the wall
        // clock (NTP, an operator, a VM restored). Reading the two is not atomic: tolerate a little.
        const double step = (wall - last.real(0)) - (monotonic - last.real(1));
        if (std::abs(step) <= kClockStepTolerance_s) return wall;   // the common case writes nothing
        store.prepare("UPDATE jobs SET lease_expires_at = lease_expires_at + ?1 WHERE state = 'running'")
            .bind(step)
            .run();
        store.prepare("UPDATE jobs SET not_before = not_before + ?1 WHERE state = 'queued' AND not_before > 0")
            .bind(step)
            .run();
        store.prepare("UPDATE attempts SET heartbeat_at = heartbeat_at + ?1 WHERE state = 'running'")
            .bind(step)
            .run();
        store.prepare("UPDATE diagnoses SET lease_expires_at = lease_expires_at + ?1 WHERE lease_expires_at IS NOT NULL")
            .bind(step)
            .run();
    }
    // A new reference: the first transaction, a reboot, or after shifting by a step.
    store
        .prepare("INSERT INTO queue_clock (id, wall_s, monotonic_s, boot_id) VALUES (1, ?1, ?2, ?3)"
                 " ON CONFLICT (id) DO UPDATE SET wall_s = ?1, monotonic_s = ?2, boot_id = ?3")
        .bind(wall, monotonic, boot)
        .run();
    return wall;
}

std::optional<Claim> JobQueue::claim(const WorkerIdentity& who, std::optional<std::int64_t> study_id,
                                     std::optional<std::int64_t> diagnosis_id) {
    const std::string& instance = instance_id();
    return store_.write([&]() -> std::optional<Claim> {
        double now = now_in_transaction();
        requeue_expired_in_transaction(now);
        Claim c;
        c.lease_token = random_hex(16);
        c.lease_s = config_.lease_s;
        std::string case_text;
        {
            // One statement picks and takes the job: no other claimer can see it queued after this.
            Statement take = store_.prepare(
                "UPDATE jobs SET state = 'running', lease_token = ?1, lease_expires_at = ?2, updated_at = ?3"
                " WHERE id = (SELECT id FROM jobs WHERE state = 'queued' AND not_before <= ?3"
                "             AND (?4 IS NULL OR study_id = ?4) AND (?5 IS NULL OR diagnosis_id = ?5)"
                "             ORDER BY id LIMIT 1)"
                " RETURNING id, study_id, case_json");
            take.bind(c.lease_token, now + config_.lease_s, now, study_id, diagnosis_id);
            if (!take.step()) return std::nullopt;
            c.job_id = take.integer(0);
            c.study_id = take.integer(1);
            case_text = take.text(2);
            take.run();
        }
        Statement number = store_.prepare("SELECT COALESCE(MAX(number), 0) + 1 FROM attempts WHERE job_id = ?");
        number.bind(c.job_id).step();
        c.attempt_number = static_cast<int>(number.integer(0));
        const WorkerHost& m = who.machine;
        store_
            .prepare("INSERT INTO attempts (job_id, number, lease_token, worker_id, host, engine_version, started_at,"
                     " heartbeat_at, slurm_job_id, slurm_array_job_id, slurm_array_task_id, cpus, memory_bytes)"
                     " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
            .bind(c.job_id, c.attempt_number, c.lease_token, who.worker_id, who.host, who.engine_version, now, now,
                  m.slurm_job_id, m.slurm_array_job_id, m.slurm_array_task_id, m.cpus, m.memory_bytes)
            .run();
        c.attempt_id = store_.last_insert_id();
        store_.prepare("UPDATE jobs SET current_attempt_id = ? WHERE id = ?").bind(c.attempt_id, c.job_id).run();
        store_.prepare("DELETE FROM progress WHERE job_id = ?").bind(c.job_id).run();
        c.case_json = nlohmann::json::parse(case_text);
        c.checkpoint_name = instance + "-job" + std::to_string(c.job_id) + ".ckpt";
        Statement stored = store_.prepare("SELECT sha256, size_bytes FROM job_checkpoints WHERE job_id = ?");
        stored.bind(c.job_id);
        if (stored.step()) c.checkpoint = CheckpointInfo{stored.text(0), static_cast<std::uint64_t>(stored.integer(1))};
        return c;
    });
}

int JobQueue::unfinished(std::optional<std::int64_t> study_id) {
    Statement s = store_.prepare(
        "SELECT COUNT(*) FROM jobs WHERE state IN ('queued', 'running') AND (?1 IS NULL OR study_id = ?1)");
    s.bind(study_id).step();
    return static_cast<int>(s.integer(0));
}

std::optional<JobQueue::HeldJob> JobQueue::find_held(const std::string& lease_token) {
    Statement s = store_.prepare(
        "SELECT id, current_attempt_id, failures, max_failures FROM jobs WHERE lease_token = ? AND state = 'running'");
    s.bind(lease_token);
    if (!s.step()) return std::nullopt;
    return HeldJob{s.integer(0), s.integer(1), static_cast<int>(s.integer(2)), static_cast<int>(s.integer(3))};
}

LeaseOutcome JobQueue::lost(const std::string& lease_token) {
    LeaseOutcome out;
    Statement s = store_.prepare(
        "SELECT a.state, j.state, j.id FROM attempts a JOIN jobs j ON j.id = a.job_id WHERE a.lease_token = ?");
    s.bind(lease_token);
    if (!s.step()) {
        out.reason = "unknown lease token";
        return out;
    }
    std::string attempt_state = s.text(0);
    out.job_state = s.text(1);
    std::string job = "job " + std::to_string(s.integer(2));
    if (attempt_state == "cancelled")
        out.reason = job + " was cancelled";
    else if (attempt_state == "lease_expired")
        out.reason = "lease expired: " + job + " was given back to the queue (now " + out.job_state + ")";
    else
        out.reason = "this attempt of " + job + " has already ended (" + attempt_state + ")";
    return out;
}

LeaseOutcome JobQueue::heartbeat(const std::string& lease_token, const std::optional<ProgressReport>& progress) {
    return store_.write([&]() -> LeaseOutcome {
        auto held = find_held(lease_token);
        if (!held) return lost(lease_token);   // refused: changes nothing
        double now = now_in_transaction();
        store_.prepare("UPDATE jobs SET lease_expires_at = ?, updated_at = ? WHERE id = ?")
            .bind(now + config_.lease_s, now, held->job_id)
            .run();
        store_.prepare("UPDATE attempts SET heartbeat_at = ? WHERE id = ?").bind(now, held->attempt_id).run();
        if (progress) {
            if (progress->resumed_from_checkpoint)
                store_.prepare("UPDATE attempts SET resumed_from_checkpoint = 1 WHERE id = ?")
                    .bind(held->attempt_id)
                    .run();
            std::optional<double> eta;
            if (progress->eta_s && std::isfinite(*progress->eta_s) && *progress->eta_s >= 0) eta = progress->eta_s;
            store_
                .prepare(
                    "INSERT INTO progress (job_id, attempt_id, phase, fraction_done, simulated_time_s,"
                    " particles_inside, eta_s, updated_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?)"
                    " ON CONFLICT (job_id) DO UPDATE SET attempt_id = excluded.attempt_id, phase = excluded.phase,"
                    " fraction_done = excluded.fraction_done, simulated_time_s = excluded.simulated_time_s,"
                    " particles_inside = excluded.particles_inside, eta_s = excluded.eta_s,"
                    " updated_at = excluded.updated_at")
                .bind(held->job_id, held->attempt_id, progress->phase,
                      std::clamp(finite_or(progress->fraction_done, 0.0), 0.0, 1.0),
                      finite_or(progress->simulated_time_s, 0.0), progress->particles_inside, eta, now)
                .run();
        }
        return {true, "", "running"};
    });
}

LeaseOutcome JobQueue::complete(const std::string& lease_token, const silo::SiloResult& result) {
    return store_.write([&]() -> LeaseOutcome {
        auto held = find_held(lease_token);
        if (!held) return lost(lease_token);   // refused: changes nothing
        double now = now_in_transaction();
        store_
            .prepare("UPDATE jobs SET state = 'done', lease_token = NULL, lease_expires_at = NULL, finished_at = ?,"
                     " updated_at = ?, last_error = NULL, error_kind = NULL WHERE id = ?")
            .bind(now, now, held->job_id)
            .run();
        store_.prepare("UPDATE attempts SET state = 'succeeded', ended_at = ?, heartbeat_at = ? WHERE id = ?")
            .bind(now, now, held->attempt_id)
            .run();
        ResultStore(store_).save(held->job_id, held->attempt_id, result);
        drop_checkpoint_in_transaction(held->job_id);   // nothing left to resume
        // Upsert: a job quicker than its first heartbeat has no progress row yet.
        store_
            .prepare("INSERT INTO progress (job_id, attempt_id, phase, fraction_done, simulated_time_s,"
                     " particles_inside, eta_s, updated_at) VALUES (?1, ?2, 'done', 1, 0, 0, 0, ?3)"
                     " ON CONFLICT (job_id) DO UPDATE SET attempt_id = ?2, phase = 'done', fraction_done = 1,"
                     " eta_s = 0, updated_at = ?3")
            .bind(held->job_id, held->attempt_id, now)
            .run();
        return {true, "", "done"};
    });
}

LeaseOutcome JobQueue::store_vtk(const std::string& lease_token, const VtkArchive& archive, std::uint64_t max_bytes,
                                 bool* kept) {
    if (kept) *kept = false;
    if (archive.snapshots < 0) throw bad_request("snapshots", "must not be negative");
    if (archive.sha256.size() != 64 || archive.sha256.find_first_not_of("0123456789abcdef") != std::string::npos)
        throw bad_request("sha256", "must be 64 lower-case hex digits");
    const bool too_large = archive.size_bytes > max_bytes;
    if (!too_large) {   // only a series that is kept must come whole
        if (archive.content.size() != archive.size_bytes)
            throw bad_request("size_bytes", "says " + std::to_string(archive.size_bytes) + " bytes, the body has " +
                                                std::to_string(archive.content.size()));
        if (sha256_hex(archive.content) != archive.sha256)
            throw bad_request("sha256", "does not match the archive (corrupted in transit?); not stored");
    }
    return store_.write([&]() -> LeaseOutcome {
        auto held = find_held(lease_token);
        if (!held) return lost(lease_token);   // refused: changes nothing
        std::string refusal;
        if (too_large)
            refusal = "the VTK series is " + std::to_string(archive.size_bytes) + " bytes, over max_vtk_bytes (" +
                      std::to_string(max_bytes) + "); not kept";
        const double now = now_in_transaction();
        store_
            .prepare("INSERT OR REPLACE INTO job_vtk (job_id, attempt_id, sha256, size_bytes, snapshots, bytes, refusal,"
                     " stored_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?)")
            .bind(held->job_id, held->attempt_id, archive.sha256, archive.size_bytes, archive.snapshots,
                  too_large ? std::optional<Blob>() : std::optional<Blob>(Blob{archive.content}),
                  too_large ? std::optional<std::string>(refusal) : std::nullopt, now)
            .run();
        if (kept) *kept = !too_large;
        return {true, refusal, "running"};
    });
}

LeaseOutcome JobQueue::store_checkpoint(const std::string& lease_token, const CheckpointBlob& checkpoint,
                                        std::uint64_t max_bytes) {
    if (checkpoint.sha256.size() != 64 || checkpoint.sha256.find_first_not_of("0123456789abcdef") != std::string::npos)
        throw bad_request("X-Granary-Sha256", "must be 64 lower-case hex digits");
    if (checkpoint.size_bytes > max_bytes)
        throw ServiceError(ErrorKind::payload_too_large, "body",
                           "the checkpoint is " + std::to_string(checkpoint.size_bytes) +
                               " bytes, over max_checkpoint_bytes (" + std::to_string(max_bytes) + "); not stored");
    if (checkpoint.content.empty()) throw bad_request("body", "empty: a checkpoint has content");
    if (checkpoint.content.size() != checkpoint.size_bytes)
        throw bad_request("X-Granary-Size-Bytes", "says " + std::to_string(checkpoint.size_bytes) +
                                                      " bytes, the body has " + std::to_string(checkpoint.content.size()));
    if (sha256_hex(checkpoint.content) != checkpoint.sha256)
        throw bad_request("X-Granary-Sha256", "does not match the checkpoint (corrupted in transit?); not stored");
    return store_.write([&]() -> LeaseOutcome {
        auto held = find_held(lease_token);
        if (!held) return lost(lease_token);   // refused: changes nothing
        const double now = now_in_transaction();
        store_
            .prepare("INSERT OR REPLACE INTO job_checkpoints (job_id, attempt_id, sha256, size_bytes, bytes, stored_at)"
                     " VALUES (?, ?, ?, ?, ?, ?)")
            .bind(held->job_id, held->attempt_id, checkpoint.sha256, checkpoint.size_bytes, Blob{checkpoint.content}, now)
            .run();
        return {true, "", "running"};
    });
}

LeaseOutcome JobQueue::fetch_checkpoint(const std::string& lease_token, std::optional<CheckpointBlob>& blob) {
    blob.reset();
    return store_.read([&]() -> LeaseOutcome {
        auto held = find_held(lease_token);
        if (!held) return lost(lease_token);
        Statement s = store_.prepare("SELECT sha256, size_bytes, bytes FROM job_checkpoints WHERE job_id = ?");
        s.bind(held->job_id);
        if (s.step()) blob = CheckpointBlob{s.blob(2), s.text(0), static_cast<std::uint64_t>(s.integer(1))};
        return {true, "", "running"};
    });
}

LeaseOutcome JobQueue::fail(const std::string& lease_token, const std::string& error, bool deterministic) {
    return store_.write([&]() -> LeaseOutcome {
        auto held = find_held(lease_token);
        if (!held) return lost(lease_token);   // refused: changes nothing
        double now = now_in_transaction();
        int failures = held->failures + 1;
        bool final = deterministic || failures >= held->max_failures;
        std::string state = final ? "failed" : "queued";
        std::string message = clip(error);
        store_
            .prepare("UPDATE jobs SET state = ?, failures = ?, lease_token = NULL, lease_expires_at = NULL,"
                     " not_before = ?, last_error = ?, error_kind = ?, finished_at = ?, updated_at = ? WHERE id = ?")
            .bind(state, failures, final ? 0.0 : now + backoff_after(failures), message,
                  deterministic ? "deterministic" : "transient", final ? std::optional<double>(now) : std::nullopt,
                  now, held->job_id)
            .run();
        store_.prepare("UPDATE attempts SET state = 'failed', ended_at = ?, error = ? WHERE id = ?")
            .bind(now, message, held->attempt_id)
            .run();
        if (final) drop_checkpoint_in_transaction(held->job_id);
        return {true, "", state};
    });
}

LeaseOutcome JobQueue::release(const std::string& lease_token) {
    return store_.write([&]() -> LeaseOutcome {
        auto held = find_held(lease_token);
        if (!held) return lost(lease_token);   // refused: changes nothing
        double now = now_in_transaction();
        requeue_in_transaction(held->job_id, now);
        store_.prepare("UPDATE attempts SET state = 'interrupted', ended_at = ? WHERE id = ?")
            .bind(now, held->attempt_id)
            .run();
        return {true, "", "queued"};
    });
}

void JobQueue::requeue_in_transaction(std::int64_t job_id, double now) {
    store_
        .prepare("UPDATE jobs SET state = 'queued', lease_token = NULL, lease_expires_at = NULL, not_before = ?,"
                 " updated_at = ? WHERE id = ?")
        .bind(now, now, job_id)
        .run();
}

int JobQueue::requeue_expired() {
    return store_.write([&] { return requeue_expired_in_transaction(now_in_transaction()); });
}

int JobQueue::requeue_expired_in_transaction(double now) {
    struct Expired {
        std::int64_t job_id, attempt_id;
        int lost;
        std::string worker, host;
        double heartbeat_at;
    };
    std::vector<Expired> expired;
    {
        Statement s = store_.prepare(
            "SELECT j.id, j.current_attempt_id, j.lost_attempts, a.worker_id, a.host, a.heartbeat_at"
            " FROM jobs j JOIN attempts a ON a.id = j.current_attempt_id"
            " WHERE j.state = 'running' AND j.lease_expires_at < ?");
        s.bind(now);
        while (s.step())
            expired.push_back({s.integer(0), s.integer(1), static_cast<int>(s.integer(2)), s.text(3), s.text(4),
                               s.real(5)});
    }
    for (const auto& e : expired) {
        // A lost worker is not the job's fault: failures stay as they are, and the job goes
        // back at once (it resumes from its checkpoint). Only a job that loses every worker
        // max_lost_attempts times (it kills them, or starves them) is stopped.
        int lost = e.lost + 1;
        bool final = lost >= config_.max_lost_attempts;
        char seconds[32];
        std::snprintf(seconds, sizeof seconds, "%.1f", now - e.heartbeat_at);
        std::string message = "lease expired: worker " + e.worker + " on " + e.host + " sent no heartbeat for " +
                              seconds + " s (crashed or cut off)";
        std::string job_error = final ? message + "; " + std::to_string(lost) +
                                            " attempts lost, the limit (max_lost_attempts) is " +
                                            std::to_string(config_.max_lost_attempts)
                                      : message;
        store_
            .prepare("UPDATE jobs SET state = ?, lost_attempts = ?, lease_token = NULL, lease_expires_at = NULL,"
                     " not_before = ?, last_error = ?, error_kind = 'lease_expired', finished_at = ?, updated_at = ?"
                     " WHERE id = ?")
            .bind(final ? "failed" : "queued", lost, now, job_error,
                  final ? std::optional<double>(now) : std::nullopt, now, e.job_id)
            .run();
        store_.prepare("UPDATE attempts SET state = 'lease_expired', ended_at = ?, error = ? WHERE id = ?")
            .bind(now, message, e.attempt_id)
            .run();
        if (final) drop_checkpoint_in_transaction(e.job_id);
    }
    return static_cast<int>(expired.size());
}

// An uploaded checkpoint is kept only while the job may still run: a retry of a failed or
// cancelled job starts it again from the beginning (the same result, later).
void JobQueue::drop_checkpoint_in_transaction(std::int64_t job_id) {
    store_.prepare("DELETE FROM job_checkpoints WHERE job_id = ?").bind(job_id).run();
}

void JobQueue::cancel_in_transaction(std::int64_t job_id, const std::string& state,
                                     std::optional<std::int64_t> attempt, double now) {
    drop_checkpoint_in_transaction(job_id);
    store_
        .prepare("UPDATE jobs SET state = 'cancelled', lease_token = NULL, lease_expires_at = NULL,"
                 " last_error = 'cancelled by user', error_kind = 'cancelled', finished_at = ?, updated_at = ?"
                 " WHERE id = ?")
        .bind(now, now, job_id)
        .run();
    if (state == "running" && attempt)
        store_.prepare("UPDATE attempts SET state = 'cancelled', ended_at = ?, error = 'cancelled by user'"
                       " WHERE id = ?")
            .bind(now, *attempt)
            .run();
}

std::string JobQueue::cancel_job(std::int64_t job_id) {
    return store_.write([&]() -> std::string {
        Statement s = store_.prepare("SELECT state, current_attempt_id FROM jobs WHERE id = ?");
        s.bind(job_id);
        if (!s.step()) throw not_found("job_id", "no job " + std::to_string(job_id));
        std::string state = s.text(0);
        auto attempt = s.opt_integer(1);
        if (state == "cancelled") return state;   // cancelling twice is harmless
        if (state == "done" || state == "failed")
            throw conflict("state", "job " + std::to_string(job_id) + " is already " + state + "; nothing to cancel");
        cancel_in_transaction(job_id, state, attempt, now_in_transaction());
        return "cancelled";
    });
}

std::string JobQueue::retry_job(std::int64_t job_id) {
    return store_.write([&]() -> std::string {
        Statement s = store_.prepare("SELECT state FROM jobs WHERE id = ?");
        s.bind(job_id);
        if (!s.step()) throw not_found("job_id", "no job " + std::to_string(job_id));
        std::string state = s.text(0);
        if (state != "failed" && state != "cancelled")
            throw conflict("state", "job " + std::to_string(job_id) + " is " + state +
                                        "; only failed or cancelled jobs can be retried");
        store_.prepare(std::string(kRequeueForRetry) + "id = ?2").bind(now_in_transaction(), job_id).run();
        return "queued";
    });
}

int JobQueue::cancel_open_jobs(const std::string& where, std::int64_t id) {
    std::vector<std::tuple<std::int64_t, std::string, std::optional<std::int64_t>>> open;
    {
        Statement s = store_.prepare("SELECT id, state, current_attempt_id FROM jobs"
                                     " WHERE " + where + " AND state IN ('queued', 'running')");
        s.bind(id);
        while (s.step()) open.emplace_back(s.integer(0), s.text(1), s.opt_integer(2));
    }
    double now = now_in_transaction();
    for (const auto& [job, state, attempt] : open) cancel_in_transaction(job, state, attempt, now);
    return static_cast<int>(open.size());
}

int JobQueue::cancel_study(std::int64_t study_id) {
    return store_.write([&] {
        Statement exists = store_.prepare("SELECT 1 FROM studies WHERE id = ?");
        exists.bind(study_id);
        if (!exists.step()) throw not_found("study_id", "no study " + std::to_string(study_id));
        return cancel_open_jobs("study_id = ?1 AND diagnosis_id IS NULL", study_id);   // a diagnosis cancels its own
    });
}

int JobQueue::cancel_diagnosis_jobs(std::int64_t diagnosis_id) {
    return store_.write([&] { return cancel_open_jobs("diagnosis_id = ?1", diagnosis_id); });
}

std::int64_t JobQueue::enqueue(Store& store, std::int64_t study_id, std::optional<std::int64_t> case_index,
                               const silo::SiloCase& c, int max_failures, double now,
                               std::optional<std::int64_t> diagnosis_id, const std::optional<std::string>& run_key) {
    store
        .prepare("INSERT INTO jobs (study_id, case_index, case_name, replicate, diameter_ratio, fines_fraction, seed,"
                 " threads, case_json, max_failures, created_at, updated_at, diagnosis_id, run_key)"
                 " VALUES (?1, COALESCE(?2, -(SELECT COALESCE(MAX(id), 0) + 1 FROM jobs)), ?3, ?4, ?5, ?6, ?7, ?8,"
                 " ?9, ?10, ?11, ?11, ?12, ?13) ON CONFLICT (run_key) DO NOTHING")
        .bind(study_id, case_index, c.name, c.replicate, c.diameter_ratio, c.fines_fraction, c.run.seed, c.run.threads,
              silo::case_to_json(c).dump(), max_failures, now, diagnosis_id, run_key)
        .run();
    if (store.changes() == 1) return store.last_insert_id();
    Statement existing = store.prepare("SELECT id FROM jobs WHERE run_key = ?");
    existing.bind(run_key);
    if (!existing.step()) throw StoreError("job insert changed nothing and no job has its run_key", 0);
    return existing.integer(0);
}

int JobQueue::retry_study(std::int64_t study_id) {
    return store_.write([&] {
        Statement exists = store_.prepare("SELECT 1 FROM studies WHERE id = ?");
        exists.bind(study_id);
        if (!exists.step()) throw not_found("study_id", "no study " + std::to_string(study_id));
        store_.prepare(std::string(kRequeueForRetry) + "study_id = ?2 AND diagnosis_id IS NULL")
            .bind(now_in_transaction(), study_id)
            .run();
        return store_.changes();
    });
}

}  // namespace granary::server
