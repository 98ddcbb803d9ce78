#include "catalog/study_catalog.hpp"

#include "catalog/job_vtk.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "store/clock.hpp"
#include "catalog/csv.hpp"
#include "common/digest.hpp"
#include "common/errors.hpp"
#include "catalog/eta.hpp"
#include "catalog/job_lookup.hpp"
#include "common/json_fields.hpp"
#include "store/queue.hpp"
#include "store/result_store.hpp"
#include "catalog/results_report.hpp"
#include "silo/study.hpp"

namespace granary::server {

using nlohmann::json;

namespace {

const char* const kStates[] = {"queued", "running", "done", "failed", "cancelled"};

json nullable(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json nullable(const std::optional<std::string>& v) { return v ? json(*v) : json(nullptr); }

// The study's overall state, from its job counts.
std::string study_state(const json& counts) {
    if (counts["running"].get<int>() > 0) return "running";
    if (counts["queued"].get<int>() > 0) return "queued";
    if (counts["failed"].get<int>() > 0) return "failed";
    if (counts["done"].get<int>() > 0) return "done";
    return "cancelled";
}

}  // namespace

void check_token_text(const std::string& value, const std::string& field, std::size_t max_length) {
    if (value.empty() || value.size() > max_length)
        throw bad_request(field, "must be 1 to " + std::to_string(max_length) + " characters");
    for (unsigned char ch : value)
        if (ch <= 0x20 || ch >= 0x7f) throw bad_request(field, "must be printable ASCII without spaces");
}

std::optional<std::int64_t> StudyCatalog::find_by_key(const std::string& key, const std::string& sha256) {
    Statement s = store_.prepare("SELECT id, source_sha256 FROM studies WHERE idempotency_key = ?");
    s.bind(key);
    if (!s.step()) return std::nullopt;
    if (s.text(1) != sha256)
        throw conflict("Idempotency-Key", "this idempotency key was already used for a different study file (study " +
                                              std::to_string(s.integer(0)) + ")");
    return s.integer(0);
}

json StudyCatalog::submit(const Submission& sub, const SubmitPolicy& policy) {
    if (sub.idempotency_key) check_token_text(*sub.idempotency_key, "Idempotency-Key", 200);
    if (!sub.source_name.empty()) check_token_text(sub.source_name, "file", 255);
    check_json_depth(sub.text, "/");
    // The stored study names its meshes by hash only, so its digest covers their content.
    const StudyWithMeshes prepared = take_inline_meshes(sub.text, policy.meshes);
    const std::string& text = prepared.text;
    if (text.size() > policy.max_study_bytes)
        throw ServiceError(ErrorKind::payload_too_large, "body",
                           "study file is " + std::to_string(text.size()) + " bytes (inline meshes aside); the limit is " +
                               std::to_string(policy.max_study_bytes));
    const std::string sha = sha256_hex(text);

    auto existing_study = [&]() -> std::optional<std::int64_t> {
        if (!sub.idempotency_key) return std::nullopt;
        return find_by_key(*sub.idempotency_key, sha);
    };
    auto reply = [&](std::int64_t id, bool created) {
        json out = study(id);
        out["created"] = created;
        return out;
    };
    if (auto id = store_.read(existing_study)) return reply(*id, false);

    // Parse outside the write transaction; a bad file is refused before anything is written.
    silo::Study parsed;
    try {
        parsed = silo::parse_study_text(text, {policy.max_particle_steps});
    } catch (const silo::StudyError& e) {
        throw bad_request(e.field, e.reason);
    }
    if (parsed.cases.empty()) throw bad_request("/", "the study expands to no cases");
    store_.read([&] { check_mesh_references(store_, text, prepared.inline_meshes); });

    auto [id, created] = store_.write([&]() -> std::pair<std::int64_t, bool> {
        if (auto id = existing_study()) return {*id, false};   // a concurrent twin won the race
        double now = now_unix();
        store_
            .prepare("INSERT INTO studies (name, source_name, source_text, source_sha256, idempotency_key,"
                     " submitted_at) VALUES (?, ?, ?, ?, ?, ?)")
            .bind(parsed.name, sub.source_name, text, sha, sub.idempotency_key, now)
            .run();
        std::int64_t study_id = store_.last_insert_id();
        for (const MeshContent& mesh : prepared.inline_meshes) MeshCatalog(store_).insert(mesh);
        for (std::size_t i = 0; i < parsed.cases.size(); ++i)
            JobQueue::enqueue(store_, study_id, static_cast<std::int64_t>(i), parsed.cases[i], policy.max_failures, now);
        return {study_id, true};
    });
    return reply(id, created);
}

json StudyCatalog::summary(std::int64_t study_id) {
    Statement head = store_.prepare(
        "SELECT name, source_name, source_sha256, idempotency_key, submitted_at FROM studies WHERE id = ?");
    head.bind(study_id);
    if (!head.step()) throw not_found("study_id", "no study " + std::to_string(study_id));
    json out = {{"id", study_id},
                {"name", head.text(0)},
                {"source_name", head.text(1)},
                {"source_sha256", head.text(2)},
                {"idempotency_key", nullable(head.opt_text(3))},
                {"submitted_at", iso8601(head.real(4))}};

    json counts = json::object();
    for (const char* state : kStates) counts[state] = 0;
    int total = 0;
    {
        Statement s = store_.prepare("SELECT state, COUNT(*) FROM jobs WHERE study_id = ? AND diagnosis_id IS NULL GROUP BY state");
        s.bind(study_id);
        while (s.step()) {
            counts[s.text(0)] = s.integer(1);
            total += static_cast<int>(s.integer(1));
        }
    }

    double now = now_unix();
    std::vector<RunningJob> running;
    int workers = 0;
    {
        Statement s = store_.prepare(
            "SELECT COALESCE(p.fraction_done, 0), p.eta_s, a.started_at FROM jobs j"
            " JOIN attempts a ON a.id = j.current_attempt_id LEFT JOIN progress p ON p.job_id = j.id"
            " WHERE j.study_id = ? AND j.diagnosis_id IS NULL AND j.state = 'running'");
        s.bind(study_id);
        while (s.step()) running.push_back({s.real(0), s.opt_real(1), now - s.real(2)});
        Statement w = store_.prepare(
            "SELECT COUNT(DISTINCT a.worker_id) FROM jobs j JOIN attempts a ON a.id = j.current_attempt_id"
            " WHERE j.state = 'running'");
        w.step();
        workers = static_cast<int>(w.integer(0));   // workers busy anywhere share this study's queue
    }
    std::optional<double> mean_duration;
    {
        Statement s = store_.prepare(
            "SELECT AVG(a.ended_at - a.started_at) FROM jobs j JOIN results r ON r.job_id = j.id"
            " JOIN attempts a ON a.id = r.attempt_id WHERE j.study_id = ? AND j.diagnosis_id IS NULL");
        s.bind(study_id).step();
        mean_duration = s.opt_real(0);
    }
    int finished_jobs = counts["done"].get<int>() + counts["failed"].get<int>() + counts["cancelled"].get<int>();
    double running_fraction = 0.0;
    for (const auto& r : running) running_fraction += r.fraction_done;
    out["state"] = study_state(counts);
    out["jobs_total"] = total;
    out["counts"] = counts;
    out["progress"] = total > 0 ? (finished_jobs + running_fraction) / total : 1.0;
    out["eta_s"] = nullable(estimate_eta_s(running, counts["queued"].get<int>(), mean_duration, workers));
    return out;
}

json StudyCatalog::job_rows(std::int64_t study_id) {
    json jobs = json::array();
    Statement s = store_.prepare(
        "SELECT j.id, j.case_name, j.replicate, j.diameter_ratio, j.fines_fraction, j.state,"
        " (SELECT COUNT(*) FROM attempts a WHERE a.job_id = j.id), p.phase, p.fraction_done, p.eta_s, j.last_error"
        " FROM jobs j LEFT JOIN progress p ON p.job_id = j.id WHERE j.study_id = ? AND j.diagnosis_id IS NULL ORDER BY j.case_index");
    s.bind(study_id);
    while (s.step()) {
        jobs.push_back({{"id", s.integer(0)},
                        {"case", s.text(1)},
                        {"replicate", s.integer(2)},
                        {"diameter_ratio", s.real(3)},
                        {"fines_fraction", s.real(4)},
                        {"state", s.text(5)},
                        {"attempts", s.integer(6)},
                        {"phase", nullable(s.opt_text(7))},
                        {"fraction_done", nullable(s.opt_real(8))},
                        {"eta_s", nullable(s.opt_real(9))},
                        {"error", nullable(s.opt_text(10))}});
    }
    return jobs;
}

json StudyCatalog::list() {
    return store_.read([&] {
        std::vector<std::int64_t> ids;
        Statement s = store_.prepare("SELECT id FROM studies ORDER BY id");
        while (s.step()) ids.push_back(s.integer(0));
        json studies = json::array();
        for (auto id : ids) studies.push_back(summary(id));
        return json{{"studies", studies}};
    });
}

json StudyCatalog::study(std::int64_t study_id) {
    return store_.read([&] {
        json out = summary(study_id);
        out["jobs"] = job_rows(study_id);
        return out;
    });
}

json StudyCatalog::job(std::int64_t job_id) {
    return store_.read([&] {
        Statement s = job_row(
            store_,
            "SELECT study_id, case_name, replicate, diameter_ratio, fines_fraction, state, failures, max_failures,"
            " last_error, error_kind, lease_expires_at, case_json, created_at, finished_at, diagnosis_id,"
            " lost_attempts FROM jobs WHERE id = ?",
            job_id);
        json out = {{"id", job_id},
                    {"study_id", s.integer(0)},
                    {"diagnosis_id", s.is_null(14) ? json(nullptr) : json(s.integer(14))},   // a diagnosis's run
                    {"case", s.text(1)},
                    {"replicate", s.integer(2)},
                    {"diameter_ratio", s.real(3)},
                    {"fines_fraction", s.real(4)},
                    {"state", s.text(5)},
                    {"failures", s.integer(6)},
                    {"max_failures", s.integer(7)},
                    {"lost_attempts", s.integer(15)},   // leases that expired: not counted as failures
                    {"error", nullable(s.opt_text(8))},
                    {"error_kind", nullable(s.opt_text(9))},
                    {"lease_expires_at", nullable(iso8601(s.opt_real(10)))},
                    {"created_at", iso8601(s.real(12))},
                    {"finished_at", nullable(iso8601(s.opt_real(13)))},
                    {"case_input", json::parse(s.text(11))}};

        json attempts = json::array();
        Statement a = store_.prepare(
            "SELECT number, state, worker_id, host, engine_version, resumed_from_checkpoint, started_at,"
            " heartbeat_at, ended_at, error FROM attempts WHERE job_id = ? ORDER BY number");
        a.bind(job_id);
        while (a.step())
            attempts.push_back({{"number", a.integer(0)},
                                {"state", a.text(1)},
                                {"lost", a.text(1) == "lease_expired"},   // its worker vanished; not a failure
                                {"worker_id", a.text(2)},
                                {"host", a.text(3)},
                                {"engine_version", a.text(4)},
                                {"resumed_from_checkpoint", a.integer(5) != 0},
                                {"started_at", iso8601(a.real(6))},
                                {"last_heartbeat_at", iso8601(a.real(7))},
                                {"ended_at", nullable(iso8601(a.opt_real(8)))},
                                {"error", nullable(a.opt_text(9))}});
        out["attempts"] = attempts;
        add_job_vtk(store_, job_id, out);

        Statement p = store_.prepare(
            "SELECT phase, fraction_done, simulated_time_s, particles_inside, eta_s, updated_at FROM progress"
            " WHERE job_id = ?");
        p.bind(job_id);
        out["progress"] = p.step() ? json{{"phase", p.text(0)},
                                          {"fraction_done", p.real(1)},
                                          {"simulated_time_s", p.real(2)},
                                          {"particles_inside", p.integer(3)},
                                          {"eta_s", nullable(p.opt_real(4))},
                                          {"updated_at", iso8601(p.real(5))}}
                                   : json(nullptr);

        Statement v = store_.prepare(
            "SELECT study_file, study_sha256, engine_version, seed, threads, host, worker_id, started_at, ended_at"
            " FROM job_provenance WHERE job_id = ?");
        v.bind(job_id).step();
        out["provenance"] = {{"study_file", v.text(0)},
                             {"study_sha256", v.text(1)},
                             {"engine_version", nullable(v.opt_text(2))},
                             {"seed", static_cast<std::uint64_t>(v.integer(3))},
                             {"threads", v.integer(4)},
                             {"host", nullable(v.opt_text(5))},
                             {"worker_id", nullable(v.opt_text(6))},
                             {"started_at", nullable(iso8601(v.opt_real(7)))},
                             {"ended_at", nullable(iso8601(v.opt_real(8)))}};

        Statement r = store_.prepare(
            // Results stored by older engines hold 0 for a Beverloo figure without porosity and for the
            // limit of one species: both read as absent.
            "SELECT flow_rate_kg_s, flow_valid, flow_r_squared, CASE WHEN porosity IS NULL THEN NULL ELSE beverloo_kg_s END,"
            " CASE WHEN (SELECT diameter_ratio FROM jobs WHERE id = job_id) > 0 THEN arteaga_tuzun_limit END, jammed,"
            " mass_left_kg, porosity, bulk_density_kg_m3, particle_count, fill_time_s, settle_time_s,"
            " discharge_time_s, steps, wall_seconds FROM results WHERE job_id = ?");
        r.bind(job_id);
        // A jammed run (or one whose fit failed) has no flow rate: null, never a number.
        out["result"] = r.step() ? json{{"flow_rate_kg_s", r.integer(1) != 0 ? nullable(r.opt_real(0)) : json(nullptr)},
                                        {"flow_valid", r.integer(1) != 0},
                                        {"flow_r_squared", nullable(r.opt_real(2))},
                                        {"beverloo_kg_s", nullable(r.opt_real(3))},
                                        {"arteaga_tuzun_limit", nullable(r.opt_real(4))},
                                        {"jammed", r.integer(5) != 0},
                                        {"mass_left_kg", nullable(r.opt_real(6))},
                                        {"porosity", nullable(r.opt_real(7))},
                                        {"bulk_density_kg_m3", nullable(r.opt_real(8))},
                                        {"particle_count", r.integer(9)},
                                        {"fill_time_s", nullable(r.opt_real(10))},
                                        {"settle_time_s", nullable(r.opt_real(11))},
                                        {"discharge_time_s", nullable(r.opt_real(12))},
                                        {"steps", r.integer(13)},
                                        {"wall_seconds", nullable(r.opt_real(14))}}
                                 : json(nullptr);
        return out;
    });
}

silo::SiloResult StudyCatalog::done_result(std::int64_t job_id) {
    return store_.read([&] {
        Statement s = job_row(store_, "SELECT state FROM jobs WHERE id = ?", job_id);
        auto result = ResultStore(store_).load(job_id);
        if (!result) throw not_done_yet(job_id, s.text(0));
        return std::move(*result);
    });
}

std::string StudyCatalog::timeseries_csv(std::int64_t job_id) { return ResultsReport::timeseries_csv(store_, job_id); }

silo::Study StudyCatalog::parsed_study(std::int64_t study_id) {
    Statement s = store_.prepare("SELECT source_text FROM studies WHERE id = ?");
    s.bind(study_id);
    if (!s.step()) throw not_found("study_id", "no study " + std::to_string(study_id));
    return silo::parse_study_text(s.text(0));
}

}  // namespace granary::server
