#include "store/run_cache.hpp"

#include "common/digest.hpp"
#include "store/clock.hpp"
#include "store/result_store.hpp"

namespace granary::server {

std::string RunCache::key(const std::string& engine_build, const std::string& case_json) {
    return sha256_hex(engine_build + "\n" + case_json);
}

std::optional<RunCache::Hit> RunCache::find(const std::string& case_json) {
    return store_.read([&]() -> std::optional<Hit> {
        // The result must still be the one the entry recorded (same attempt) of a job still done.
        Statement s = store_.prepare(
            "SELECT c.job_id, j.diagnosis_id FROM run_cache c"
            " JOIN jobs j ON j.id = c.job_id AND j.state = 'done'"
            " JOIN results r ON r.job_id = c.job_id AND r.attempt_id = c.attempt_id"
            " WHERE c.key_sha256 = ? AND c.engine_build = ? AND c.case_json = ? AND j.case_json = c.case_json");
        s.bind(key(engine_build_, case_json), engine_build_, case_json);
        if (!s.step()) return std::nullopt;
        Hit hit;
        hit.job_id = s.integer(0);
        hit.diagnosis_id = s.opt_integer(1);
        std::optional<silo::SiloResult> r = ResultStore(store_).load(hit.job_id);
        if (!r) return std::nullopt;
        hit.result = std::move(*r);
        return hit;
    });
}

bool RunCache::remember(std::int64_t job_id, const std::string& engine_version) {
    Statement s = store_.prepare(
        "SELECT j.case_json, r.attempt_id FROM jobs j JOIN results r ON r.job_id = j.id"
        " JOIN attempts a ON a.id = r.attempt_id WHERE j.id = ? AND j.state = 'done' AND a.engine_version = ?");
    s.bind(job_id, engine_version);
    if (!s.step()) return false;
    const std::string case_json = s.text(0);
    const std::int64_t attempt_id = s.integer(1);
    // A row already under this key stays: it is this run, or (a digest collision) another run
    // that find() tells apart by the full key.
    store_
        .prepare("INSERT INTO run_cache (key_sha256, engine_build, case_json, job_id, attempt_id, created_at)"
                 " VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (key_sha256) DO NOTHING")
        .bind(key(engine_build_, case_json), engine_build_, case_json, job_id, attempt_id, now_unix())
        .run();
    return store_.changes() == 1;
}

}  // namespace granary::server
