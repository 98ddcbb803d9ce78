#include "api/diagnosis_service.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <thread>

#include "store/clock.hpp"
#include "diagnosis/report.hpp"
#include "diagnosis/scale_transfer.hpp"
#include "common/digest.hpp"
#include "common/errors.hpp"
#include "jobs/local_job_source.hpp"
#include "catalog/measured_catalog.hpp"
#include "store/result_store.hpp"
#include "store/run_cache.hpp"
#include "silo/case_json.hpp"
#include "silo/study.hpp"
#include "catalog/study_catalog.hpp"
#include "jobs/worker.hpp"

namespace granary::server {

using nlohmann::json;

namespace {

json nullable(const std::optional<std::string>& v) { return v ? json(*v) : json(nullptr); }
json nullable(const std::optional<double>& v) { return v ? json(iso8601(*v)) : json(nullptr); }

// A bad option or a case split the measured data cannot make: 400, naming the field.
ServiceError refused(const diagnosis::DiagnosisError& e) { return bad_request(e.field, e.reason); }

}  // namespace

// ---- catalog ------------------------------------------------------------------------------

json DiagnosisCatalog::submit(std::int64_t study_id, const json& options, const std::optional<std::string>& key) {
    diagnosis::DiagnosisOptions parsed;
    try {
        parsed = diagnosis::options_from_json(options);
    } catch (const diagnosis::DiagnosisError& e) {
        throw refused(e);
    }
    if (key) check_token_text(*key, "Idempotency-Key", 200);
    const std::string options_text = options.dump();
    auto existing = [&]() -> std::optional<std::int64_t> {
        if (!key) return std::nullopt;
        Statement s = store_.prepare("SELECT id, study_id, options_json FROM diagnoses WHERE idempotency_key = ?");
        s.bind(*key);
        if (!s.step()) return std::nullopt;
        if (s.integer(1) != study_id || s.text(2) != options_text)
            throw conflict("Idempotency-Key",
                           "already used for a different diagnose request (diagnosis " + std::to_string(s.integer(0)) + ")");
        return s.integer(0);
    };
    auto reply = [&](std::int64_t id, bool created) {
        json out = diagnosis(id);
        out["created"] = created;
        return out;
    };
    if (auto id = store_.read(existing)) return reply(*id, false);

    const silo::Study study = StudyCatalog(store_).parsed_study(study_id);
    const auto measured = MeasuredCatalog(store_).latest(study_id);
    if (!measured)
        throw conflict("measured", "study " + std::to_string(study_id) +
                                       " has no measured data; upload it first (POST /api/studies/" +
                                       std::to_string(study_id) + "/measured)");
    for (std::size_t i = 0; i < parsed.held_out_cases.size(); ++i)
        if (std::none_of(study.cases.begin(), study.cases.end(),
                         [&](const silo::SiloCase& c) { return c.name == parsed.held_out_cases[i]; }))
            throw bad_request("/held_out_cases/" + std::to_string(i),
                              "no case '" + parsed.held_out_cases[i] + "' in study " + std::to_string(study_id));
    try {
        diagnosis::split_cases(study.cases, measured->data, parsed);
    } catch (const diagnosis::DiagnosisError& e) {
        throw refused(e);
    }
    if (parsed.fit_scale < 1.0)
        for (const silo::SiloCase& c : study.cases) {
            try {
                silo::rescaled(c, parsed.fit_scale);
            } catch (const silo::StudyError& e) {
                throw bad_request("/fit_scale", "case " + c.name + " cannot be shrunk: " + e.reason);
            }
        }

    auto [id, created] = store_.write([&]() -> std::pair<std::int64_t, bool> {
        if (auto id = existing()) return {*id, false};   // a concurrent twin won the race
        const double now = now_unix();
        store_
            .prepare("INSERT INTO diagnoses (study_id, measured_id, options_json, idempotency_key, created_at,"
                     " updated_at, message) VALUES (?, ?, ?, ?, ?, ?, 'waiting for the orchestrator')")
            .bind(study_id, measured->id, options_text, key, now, now)
            .run();
        return {store_.last_insert_id(), true};
    });
    return reply(id, created);
}

json DiagnosisCatalog::diagnosis(std::int64_t id, bool with_report) {
    return store_.read([&] {
        Statement s = store_.prepare(
            "SELECT d.study_id, d.measured_id, m.version, d.status, d.stage, d.message, d.runs_done, d.runs_planned,"
            " d.fraction, d.options_json, d.verdict, d.error, d.resumes, d.created_at, d.started_at, d.updated_at,"
            " d.finished_at, d.report_json, d.idempotency_key"
            " FROM diagnoses d JOIN measured_datasets m ON m.id = d.measured_id WHERE d.id = ?");
        s.bind(id);
        if (!s.step()) throw not_found("diagnosis_id", "no diagnosis " + std::to_string(id));
        json report = s.is_null(17) ? json(nullptr) : json::parse(s.text(17));
        json out = {{"id", id},
                    {"study_id", s.integer(0)},
                    {"measured_id", s.integer(1)},
                    {"measured_version", s.integer(2)},
                    {"status", s.text(3)},
                    {"progress",
                     {{"stage", nullable(s.opt_text(4))},
                      {"message", nullable(s.opt_text(5))},
                      {"runs_done", s.integer(6)},
                      {"runs_planned", s.integer(7)},
                      {"fraction", s.real(8)}}},
                    {"options", json::parse(s.text(9))},
                    {"verdict", nullable(s.opt_text(10))},
                    {"causes", report.is_object() ? report["causes"] : json(nullptr)},
                    {"summary", report.is_object() ? report["summary"] : json(nullptr)},
                    {"error", nullable(s.opt_text(11))},
                    {"resumes", s.integer(12)},
                    {"created_at", iso8601(s.real(13))},
                    {"started_at", nullable(s.opt_real(14))},
                    {"updated_at", iso8601(s.real(15))},
                    {"finished_at", nullable(s.opt_real(16))},
                    {"idempotency_key", nullable(s.opt_text(18))}};
        json jobs = {{"queued", 0}, {"running", 0}, {"done", 0}, {"failed", 0}, {"cancelled", 0}};
        Statement j = store_.prepare("SELECT state, COUNT(*) FROM jobs WHERE diagnosis_id = ? GROUP BY state");
        j.bind(id);
        while (j.step()) jobs[j.text(0)] = j.integer(1);
        out["jobs"] = jobs;
        if (with_report) out["report"] = report;
        return out;
    });
}

json DiagnosisCatalog::list(std::int64_t study_id) {
    StudyCatalog(store_).parsed_study(study_id);   // not_found
    std::vector<std::int64_t> ids;
    {
        Statement s = store_.prepare("SELECT id FROM diagnoses WHERE study_id = ? ORDER BY id");
        s.bind(study_id);
        while (s.step()) ids.push_back(s.integer(0));
    }
    json out = json::array();
    for (auto id : ids) out.push_back(diagnosis(id, false));
    return {{"study_id", study_id}, {"diagnoses", out}};
}

std::string DiagnosisCatalog::report_text(std::int64_t id) {
    Statement s = store_.prepare("SELECT status, report_text, error FROM diagnoses WHERE id = ?");
    s.bind(id);
    if (!s.step()) throw not_found("diagnosis_id", "no diagnosis " + std::to_string(id));
    if (s.is_null(1))
        throw conflict("status", "diagnosis " + std::to_string(id) + " is " + s.text(0) +
                                     (s.is_null(2) ? "" : " (" + s.text(2) + ")") + "; the report exists once it is done");
    return s.text(1);
}

json DiagnosisCatalog::cancel(std::int64_t id) {
    store_.write([&] {
        Statement s = store_.prepare("SELECT status FROM diagnoses WHERE id = ?");
        s.bind(id);
        if (!s.step()) throw not_found("diagnosis_id", "no diagnosis " + std::to_string(id));
        const std::string status = s.text(0);
        if (status == "cancelled") return;   // cancelling twice is harmless
        if (status == "done" || status == "failed")
            throw conflict("status", "diagnosis " + std::to_string(id) + " is already " + status + "; nothing to cancel");
        const double now = now_unix();
        store_
            .prepare("UPDATE diagnoses SET status = 'cancelled', owner = NULL, lease_expires_at = NULL,"
                     " message = 'cancelled by user', finished_at = ?1, updated_at = ?1 WHERE id = ?2")
            .bind(now, id)
            .run();
    });
    JobQueue(store_).cancel_diagnosis_jobs(id);   // the orchestrator also stops at its next look
    return diagnosis(id, false);
}

// ---- orchestrator -------------------------------------------------------------------------

namespace {

struct OrchestratorStopping {};   // stop requested: release the lease, the diagnosis stays running
struct LeaseLost {                // another orchestrator holds the diagnosis now
    std::string why;
};

silo::SiloResult failed_result(const silo::SiloCase& c, const std::string& state, const std::string& error) {
    silo::SiloResult r;   // no segregation samples, invalid flow fit: unscorable where it failed
    r.case_name = c.name;
    r.replicate = c.replicate;
    r.scale = c.scale;
    r.warnings.push_back("run " + state + ": " + error);
    return r;
}

}  // namespace

// One diagnosis taken up by this orchestrator: the runner and progress sink of diagnosis::diagnose.
class DiagnosisOrchestrator::Drive {
public:
    Drive(DiagnosisOrchestrator& o, std::int64_t id, std::int64_t study_id, const std::atomic<bool>& stop)
        : o_(o), store_(o.db_path_), id_(id), study_id_(study_id), stop_(stop) {}

    // Runs the batch: a case this engine build has run before (in any diagnosis) is taken from
    // the run cache; the others become jobs, and each that a worker of this build finishes is
    // entered in the cache.
    std::vector<silo::SiloResult> run_batch(const std::vector<silo::SiloCase>& cases) {
        RunCache cache(store_, o_.options_.engine_build);
        std::vector<std::string> texts;
        std::vector<std::optional<silo::SiloResult>> out(cases.size());
        int from_cache = 0;
        for (std::size_t i = 0; i < cases.size(); ++i) {
            texts.push_back(silo::case_to_json(cases[i]).dump());
            std::optional<RunCache::Hit> hit = cache.find(texts[i]);
            if (!hit) continue;
            ++from_cache;
            if (hit->diagnosis_id != id_) ++runs_reused_;   // its own runs, found again after a resume, are not reuse
            out[i] = std::move(hit->result);
        }
        std::map<std::size_t, std::int64_t> ids;   // case index -> job, for the cases not in the cache
        store_.write([&] {
            const double now = now_unix();
            for (std::size_t i = 0; i < cases.size(); ++i) {
                if (out[i]) continue;
                const std::string key = sha256_hex("diagnosis " + std::to_string(id_) + "\n" + texts[i]);
                ids[i] = JobQueue::enqueue(store_, study_id_, std::nullopt, cases[i], o_.options_.queue.max_failures, now,
                                           id_, key);
            }
        });
        std::map<std::int64_t, std::pair<std::string, std::string>> state;   // job -> (state, last error)
        auto ended = [&](const std::pair<const std::size_t, std::int64_t>& job) {
            const std::string& st = state[job.second].first;
            return st == "done" || st == "failed" || st == "cancelled";
        };
        for (int reported = -1;;) {
            state.clear();
            Statement s = store_.prepare("SELECT id, state, COALESCE(last_error, '') FROM jobs WHERE diagnosis_id = ?");
            s.bind(id_);
            while (s.step()) state[s.integer(0)] = {s.text(1), s.text(2)};
            const int finished = from_cache + static_cast<int>(std::count_if(ids.begin(), ids.end(), ended));
            if (finished != reported || lease_half_gone()) {
                reported = finished;
                write_progress(finished, static_cast<int>(cases.size()));
            }
            if (finished == static_cast<int>(cases.size())) break;
            if (stop_.load()) throw OrchestratorStopping{};
            std::this_thread::sleep_for(std::chrono::duration<double>(o_.options_.poll_s));
        }
        ResultStore results(store_);
        for (const auto& [i, job] : ids) {
            const auto& [st, error] = state[job];
            std::optional<silo::SiloResult> r = st == "done" ? results.load(job) : std::nullopt;
            out[i] = r ? std::move(*r) : failed_result(cases[i], st, error);
        }
        store_.write([&] {
            for (const auto& [i, job] : ids)
                if (state[job].first == "done") cache.remember(job, engine_version());
        });
        in_batch_ = 0;
        std::vector<silo::SiloResult> batch;
        for (auto& r : out) batch.push_back(std::move(*r));
        return batch;
    }

    int runs_reused() const { return runs_reused_; }

    void on_progress(const diagnosis::DiagnosisProgress& p) {
        last_ = p;
        write_progress(0, 0);
        o_.log("diagnosis " + std::to_string(id_) + ": " + p.stage + ", " + std::to_string(p.runs_done) + "/" +
               std::to_string(std::max(p.runs_planned, p.runs_done)) + " runs: " + p.message);
    }

    // Ends the diagnosis (status done, failed or cancelled) if this orchestrator still holds it.
    void finish(const std::string& status, const std::optional<std::string>& error,
                const diagnosis::DiagnosisReport* report) {
        if (!report) return finish(status, error, std::nullopt, std::nullopt, std::nullopt);
        finish(status, error, diagnosis::verdict_name(report->verdict), diagnosis::to_json(*report), diagnosis::to_text(*report));
    }
    void finish(const std::string& status, const std::optional<std::string>& error, const std::optional<std::string>& verdict,
                const std::optional<json>& report_json, const std::optional<std::string>& report_text) {
        const double now = now_unix();
        store_.write([&] {
            store_
                .prepare("UPDATE diagnoses SET status = ?1, error = ?2, verdict = ?3, report_json = ?4, report_text = ?5,"
                         " stage = CASE WHEN ?1 = 'done' THEN 'done' ELSE stage END,"
                         " fraction = CASE WHEN ?1 = 'done' THEN 1 ELSE fraction END,"
                         " message = CASE WHEN ?1 = 'done' THEN 'finished' ELSE COALESCE(?2, message) END,"
                         " owner = NULL, lease_expires_at = NULL, finished_at = ?6, updated_at = ?6"
                         " WHERE id = ?7 AND owner = ?8 AND status = 'running'")
                .bind(status, error, verdict,
                      report_json ? std::optional(report_json->dump(-1, ' ', false, json::error_handler_t::replace))
                                  : std::nullopt,
                      report_text, now, id_, o_.owner_)
                .run();
        });
    }

    void release() {
        store_.write([&] {
            store_.prepare("UPDATE diagnoses SET owner = NULL, lease_expires_at = NULL, updated_at = ? WHERE id = ? AND owner = ?")
                .bind(now_unix(), id_, o_.owner_)
                .run();
        });
    }

private:
    bool lease_half_gone() const {
        return std::chrono::steady_clock::now() - last_write_ > std::chrono::duration<double>(o_.options_.queue.lease_s / 4);
    }

    // Progress (the engine's, plus the runs of the current batch that have finished) and the
    // lease, in one statement; throws when the diagnosis is no longer this orchestrator's.
    void write_progress(int finished_in_batch, int batch_size) {
        if (batch_size > 0) in_batch_ = finished_in_batch;
        const int done = last_.runs_done + in_batch_;
        const int planned = std::max(last_.runs_planned, done);
        double now = 0;
        const int changed = store_.write([&] {
            now = lease_clock_now(store_, o_.clock());
            store_
                .prepare("UPDATE diagnoses SET stage = ?, message = ?, runs_done = ?, runs_planned = ?, fraction = ?,"
                         " lease_expires_at = ?, updated_at = ? WHERE id = ? AND owner = ? AND status = 'running'")
                .bind(last_.stage.empty() ? std::optional<std::string>() : last_.stage,
                      batch_size > 0 ? last_.message + ": " + std::to_string(finished_in_batch) + " of " +
                                           std::to_string(batch_size) + " runs finished"
                                     : last_.message,
                      done, planned, planned > 0 ? static_cast<double>(done) / planned : 0.0,
                      now + o_.options_.queue.lease_s, now, id_, o_.owner_)
                .run();
            return store_.changes();
        });
        last_write_ = std::chrono::steady_clock::now();
        if (changed == 1) return;
        Statement s = store_.prepare("SELECT status FROM diagnoses WHERE id = ?");
        s.bind(id_);
        if (s.step() && s.text(0) == "cancelled") throw diagnosis::DiagnosisCancelled();
        throw LeaseLost{"diagnosis " + std::to_string(id_) + " is held by another orchestrator now"};
    }

    DiagnosisOrchestrator& o_;
    Store store_;
    std::int64_t id_, study_id_;
    const std::atomic<bool>& stop_;
    diagnosis::DiagnosisProgress last_;
    int in_batch_ = 0;
    int runs_reused_ = 0;
    std::chrono::steady_clock::time_point last_write_ = std::chrono::steady_clock::now();
};

DiagnosisOrchestrator::DiagnosisOrchestrator(std::string db_path, OrchestratorOptions options)
    : db_path_(std::move(db_path)), options_(std::move(options)), owner_("orchestrator:" + make_worker_id()) {}

void DiagnosisOrchestrator::log(const std::string& line) const {
    if (options_.log) return options_.log(line);
    std::fprintf(stderr, "%s %s: %s\n", iso8601(now_unix()).c_str(), owner_.c_str(), line.c_str());
}

bool DiagnosisOrchestrator::run_one(const std::atomic<bool>& stop, std::optional<std::int64_t> only) {
    Store store(db_path_);
    struct Taken {
        std::int64_t id, study_id, measured_id;
        std::string options;
        bool resumed;
    };
    const std::optional<Taken> taken = store.write([&]() -> std::optional<Taken> {
        const double now = lease_clock_now(store, clock());
        Statement take = store.prepare(
            "UPDATE diagnoses SET owner = ?1, lease_expires_at = ?2 + ?3, started_at = COALESCE(started_at, ?2),"
            " resumes = resumes + (status = 'running'), status = 'running', updated_at = ?2"
            " WHERE id = (SELECT id FROM diagnoses WHERE status IN ('queued', 'running')"
            "             AND (owner IS NULL OR lease_expires_at < ?2) AND (?4 IS NULL OR id = ?4) ORDER BY id LIMIT 1)"
            " RETURNING id, study_id, measured_id, options_json, resumes");
        take.bind(owner_, now, options_.queue.lease_s, only);
        if (!take.step()) return std::nullopt;
        Taken t{take.integer(0), take.integer(1), take.integer(2), take.text(3), take.integer(4) > 0};
        take.run();
        return t;
    });
    if (!taken) return false;
    const std::string label = "diagnosis " + std::to_string(taken->id);
    log(label + (taken->resumed ? ": resumed" : ": started"));

    Drive drive(*this, taken->id, taken->study_id, stop);
    try {
        const silo::Study study = StudyCatalog(store).parsed_study(taken->study_id);
        const analysis::MeasuredDataset measured = MeasuredCatalog(store).by_id(taken->measured_id).data;
        const diagnosis::DiagnosisOptions options = diagnosis::options_from_json(json::parse(taken->options));
        const auto run = [&](const std::vector<silo::SiloCase>& c) { return drive.run_batch(c); };
        const auto on_progress = [&](const diagnosis::DiagnosisProgress& p) { drive.on_progress(p); };
        if (options.fit_scale < 1.0) {
            diagnosis::ScaleTransferReport report =
                diagnosis::diagnose_across_scales(study.cases, measured, options, run, on_progress);
            report.runs_reused = drive.runs_reused();
            drive.finish("done", std::nullopt, diagnosis::verdict_name(report.reduced.verdict), diagnosis::to_json(report),
                         diagnosis::to_text(report));
            log(label + ": done, " + diagnosis::verdict_name(report.reduced.verdict) +
                (report.carries_over ? ", carries over to the measured scale" : ""));
        } else {
            diagnosis::DiagnosisReport report = diagnosis::diagnose(study.cases, measured, options, run, on_progress);
            report.runs_reused = drive.runs_reused();
            drive.finish("done", std::nullopt, &report);
            log(label + ": done, " + diagnosis::verdict_name(report.verdict));
        }
    } catch (const OrchestratorStopping&) {
        drive.release();
        log(label + ": stopping; released (it resumes when an orchestrator starts again)");
    } catch (const diagnosis::DiagnosisCancelled&) {
        log(label + ": cancelled");
    } catch (const LeaseLost& e) {
        log(label + ": " + e.why);
    } catch (const StoreError& e) {
        // The database, not the diagnosis: give it back and take it up again later.
        log(label + ": database trouble, released for a later retry: " + e.what());
        try {
            drive.release();
        } catch (const std::exception&) {
        }
    } catch (const std::exception& e) {
        drive.finish("failed", std::string(e.what()), nullptr);
        log(label + ": failed: " + e.what());
    }
    return true;
}

void DiagnosisOrchestrator::run(const std::atomic<bool>& stop) {
    while (!stop.load()) {
        bool worked = false;
        try {
            worked = run_one(stop);
        } catch (const std::exception& e) {
            log(std::string("cannot take up a diagnosis: ") + e.what());
        }
        if (worked) continue;
        for (auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.poll_s * 4);
             !stop.load() && std::chrono::steady_clock::now() < until;)
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

bool run_diagnosis_here(const std::string& db, std::int64_t study_id, std::int64_t diagnosis_id,
                        const CaseRunner& runner, const QueueConfig& queue, const std::atomic<bool>& stop,
                        const std::function<void(const std::string&)>& log, const WorkerOptions& worker_options) {
    std::atomic<bool> worker_stop{false};
    std::thread orchestrator([&] {
        try {
            if (!DiagnosisOrchestrator(db, {queue, 0.1, log}).run_one(stop, diagnosis_id))
                log("diagnosis " + std::to_string(diagnosis_id) + " is not open here (ended, or driven by a server)");
        } catch (const std::exception& e) {
            log(std::string("diagnosis: ") + e.what());
        }
        worker_stop = true;
    });
    // The worker stops with the diagnosis, or at once on a stop request (checkpointing its job).
    std::thread relay([&] {
        while (!worker_stop.load()) {
            if (stop.load()) worker_stop = true;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    });
    LocalJobSource source(db, queue, study_id, diagnosis_id);
    WorkerOptions options = worker_options;
    if (options.checkpoint_dir.empty()) options.checkpoint_dir = checkpoint_dir_for(db);
    options.idle_poll_s = std::min(options.idle_poll_s, 0.1);
    options.log = log;
    WorkerIdentity who{make_worker_id(), host_name(), engine_version()};
    Worker(source, runner, who, options, worker_stop).run();
    orchestrator.join();
    relay.join();
    return !stop.load();
}

}  // namespace granary::server
