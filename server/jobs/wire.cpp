#include "jobs/wire.hpp"

#include <algorithm>
#include <cmath>

#include "common/json_fields.hpp"

namespace granary::server::wire {

using nlohmann::json;

namespace {

// An optional integer field within [low, high]: the worker's environment is data.
std::optional<std::int64_t> bounded(FieldReader& r, const std::string& key, std::int64_t low, std::int64_t high) {
    std::optional<std::int64_t> v = r.optional_integer(key);
    if (v && (*v < low || *v > high))
        throw bad_request(r.where(key), "must be an integer from " + std::to_string(low) + " to " + std::to_string(high));
    return v;
}

void put(json& j, const char* key, const std::optional<std::int64_t>& v) {
    if (v) j[key] = *v;
}

}  // namespace

json to_json(const WorkerIdentity& who) {
    json j{{"worker_id", who.worker_id}, {"host", who.host}, {"engine_version", who.engine_version}};
    const WorkerHost& m = who.machine;
    put(j, "slurm_job_id", m.slurm_job_id);
    put(j, "slurm_array_job_id", m.slurm_array_job_id);
    put(j, "slurm_array_task_id", m.slurm_array_task_id);
    put(j, "cpus", m.cpus);
    put(j, "memory_bytes", m.memory_bytes);
    return j;
}

WorkerIdentity identity_from(FieldReader& body) {
    WorkerIdentity who;
    who.worker_id = body.string("worker_id", 200);
    who.host = body.string("host", 255);
    who.engine_version = body.string("engine_version", 100);
    WorkerHost& m = who.machine;
    m.slurm_job_id = bounded(body, "slurm_job_id", 1, kMaxSlurmId);
    m.slurm_array_job_id = bounded(body, "slurm_array_job_id", 1, kMaxSlurmId);
    m.slurm_array_task_id = bounded(body, "slurm_array_task_id", 0, kMaxSlurmId);
    m.cpus = bounded(body, "cpus", 1, kMaxWorkerCpus);
    m.memory_bytes = bounded(body, "memory_bytes", 1, kMaxWorkerMemoryBytes);
    return who;
}

json to_json(const Claim& c) {
    return {{"job_id", c.job_id},
            {"study_id", c.study_id},
            {"attempt_id", c.attempt_id},
            {"attempt", c.attempt_number},
            {"lease_token", c.lease_token},
            {"lease_s", c.lease_s},
            {"case", c.case_json},
            {"checkpoint_name", c.checkpoint_name},
            {"checkpoint", c.checkpoint ? json{{"sha256", c.checkpoint->sha256}, {"size_bytes", c.checkpoint->size_bytes}}
                                        : json(nullptr)}};
}

Claim claim_from_json(const json& j) {
    FieldReader r(j, "");
    Claim c;
    c.job_id = r.integer("job_id");
    c.study_id = r.integer("study_id");
    c.attempt_id = r.integer("attempt_id");
    c.attempt_number = static_cast<int>(r.integer("attempt"));
    c.lease_token = r.string("lease_token", 200);
    c.lease_s = r.number("lease_s");
    c.case_json = r.object("case");
    c.checkpoint_name = r.string("checkpoint_name", 255);
    // A file name in the worker's checkpoint folder, never a path: the worker writes and reads it.
    const bool plain_name = !c.checkpoint_name.empty() && c.checkpoint_name.front() != '.' &&
                            c.checkpoint_name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                                "0123456789._-") == std::string::npos;
    if (!plain_name)
        throw bad_request(r.where("checkpoint_name"), "must be a plain file name (letters, digits, '.', '_', '-'; not "
                                                      "starting with '.')");
    if (r.present("checkpoint")) {
        FieldReader k(r.object("checkpoint"), "/checkpoint");
        CheckpointInfo info;
        info.sha256 = k.string("sha256", 64);
        const std::int64_t size = k.integer("size_bytes");
        if (size < 1) throw bad_request(k.where("size_bytes"), "must be positive");
        info.size_bytes = static_cast<std::uint64_t>(size);
        k.finish();
        c.checkpoint = info;
    }
    r.finish();
    return c;
}

json to_json(const ClaimOutcome& o) {
    return {{"claim", o.claim ? to_json(*o.claim) : json(nullptr)}, {"unfinished", o.unfinished}};
}

ClaimOutcome claim_outcome_from_json(const json& j) {
    FieldReader r(j, "");
    ClaimOutcome o;
    if (r.present("claim")) o.claim = claim_from_json(r.object("claim"));
    o.unfinished = static_cast<int>(r.integer("unfinished"));
    r.finish();
    return o;
}

json to_json(const ProgressReport& p) {
    return {{"phase", p.phase},
            {"fraction_done", p.fraction_done},
            {"simulated_time_s", p.simulated_time_s},
            {"particles_inside", p.particles_inside},
            {"eta_s", p.eta_s ? json(*p.eta_s) : json(nullptr)},
            {"resumed_from_checkpoint", p.resumed_from_checkpoint}};
}

ProgressReport progress_from_json(const json& j, const std::string& path) {
    FieldReader r(j, path);
    ProgressReport p;
    p.phase = r.string("phase", 64);
    p.fraction_done = r.number("fraction_done");
    if (p.fraction_done < 0 || p.fraction_done > 1) throw bad_request(r.where("fraction_done"), "must be in [0, 1]");
    p.simulated_time_s = r.number("simulated_time_s");
    p.particles_inside = r.integer("particles_inside");
    p.eta_s = r.optional_number("eta_s");
    p.resumed_from_checkpoint = r.optional_boolean("resumed_from_checkpoint").value_or(false);
    r.finish();
    return p;
}

ProgressReport progress_report(const silo::RunProgress& progress, bool resumed_from_checkpoint) {
    ProgressReport p;
    p.phase = progress.phase;
    p.fraction_done = std::isfinite(progress.fraction_done) ? std::clamp(progress.fraction_done, 0.0, 1.0) : 0.0;
    p.simulated_time_s = std::isfinite(progress.simulated_time_s) ? progress.simulated_time_s : 0.0;
    p.particles_inside = progress.particles_inside;
    if (std::isfinite(progress.eta_s) && progress.eta_s >= 0) p.eta_s = progress.eta_s;
    p.resumed_from_checkpoint = resumed_from_checkpoint;
    return p;
}

}  // namespace granary::server::wire
