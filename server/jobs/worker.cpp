#include "jobs/worker.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "store/clock.hpp"
#include "common/digest.hpp"
#include "silo/study.hpp"
#include "silo/study_meshes.hpp"
#include "jobs/ustar.hpp"
#include "silo/case_json.hpp"
#include "common/text_clip.hpp"
#include "version.hpp"
#include "jobs/wire.hpp"

#ifndef GRANARY_GIT_HASH
#define GRANARY_GIT_HASH "unknown"
#endif

namespace granary::server {

namespace fs = std::filesystem;

namespace {

std::string job_label(const Claim& c) {
    std::string name = c.case_json.is_object() && c.case_json.contains("name") && c.case_json["name"].is_string()
                           ? c.case_json["name"].get<std::string>()
                           : "?";
    return "job " + std::to_string(c.job_id) + " (" + name + ", attempt " + std::to_string(c.attempt_number) + ")";
}

}  // namespace

std::string host_name() {
    char buffer[256] = {};
    if (gethostname(buffer, sizeof buffer - 1) != 0) return "unknown-host";
    return buffer;
}

std::string make_worker_id() { return host_name() + ":" + std::to_string(getpid()) + ":" + random_hex(3); }

const char* engine_version() { return granary_commit(); }

// One claimed job in flight: the runner on the calling thread, heartbeats on a second one.
class Worker::JobRun {
public:
    // checkpoint: the engine's checkpoint file; when the source keeps checkpoints, each new one
    // the engine writes is uploaded between heartbeats.
    JobRun(Worker& worker, const Claim& claim, bool resumed, std::string checkpoint)
        : worker_(worker), claim_(claim), resumed_(resumed), checkpoint_(std::move(checkpoint)) {
        if (!checkpoint_.empty() && worker_.source_.keeps_checkpoints()) {
            upload_checkpoints_ = true;
            uploaded_ = checkpoint_time();   // one resumed from is on the source already
        }
        double lease = claim.lease_s > 0 ? claim.lease_s : 30.0;
        // Often enough to keep the lease with margin and to pass progress on while it is fresh.
        heartbeat_every_s_ = worker.options_.heartbeat_every_s > 0
                                 ? worker.options_.heartbeat_every_s
                                 : std::min(lease / 4, std::max(0.5, worker.options_.progress_every_s));
        thread_ = std::thread([this] { heartbeat_loop(); });
    }
    ~JobRun() { finish(); }

    void finish() {
        {
            std::lock_guard lock(mutex_);
            finished_ = true;
        }
        wake_.notify_all();
        if (thread_.joinable()) thread_.join();
    }

    void on_progress(const silo::RunProgress& p) {
        std::lock_guard lock(mutex_);
        progress_ = wire::progress_report(p, resumed_);
    }

    // After finish(): hands the latest checkpoint to the source if it has not got it yet.
    // Returns true when the source holds the checkpoint the run last wrote.
    bool upload_latest_checkpoint() {
        if (!upload_checkpoints_) return false;
        return upload_if_new();
    }

    const std::atomic<bool>* stop_flag() const { return &stop_run_; }
    bool lease_lost() const { return lease_lost_; }
    const std::string& lost_reason() const { return lost_reason_; }

private:
    void heartbeat_loop() {
        using clock = std::chrono::steady_clock;
        auto next_beat = clock::now();   // the first beat at once: it reports a resume early
        auto next_log = clock::now() + std::chrono::duration_cast<clock::duration>(
                                           std::chrono::duration<double>(worker_.options_.progress_log_every_s));
        auto next_upload_check = clock::now();
        std::unique_lock lock(mutex_);
        while (!finished_) {
            // The runner watches one flag; fold the worker's stop request into it promptly.
            if (worker_.stop_.load()) stop_run_ = true;
            auto now = clock::now();
            if (now >= next_beat) {
                ProgressReport report = progress_.value_or(ProgressReport{"starting", 0, 0, 0, std::nullopt, resumed_});
                lock.unlock();
                beat(report);
                lock.lock();
                next_beat = clock::now() + std::chrono::duration_cast<clock::duration>(
                                               std::chrono::duration<double>(heartbeat_every_s_));
            }
            if (upload_checkpoints_ && !stop_run_ && now >= next_upload_check) {
                lock.unlock();
                upload_if_new();
                lock.lock();
                next_upload_check = clock::now() + std::chrono::seconds(1);
            }
            if (worker_.options_.progress_log_every_s > 0 && now >= next_log && progress_) {
                char line[160];
                std::snprintf(line, sizeof line, ": %s %.0f%%%s", progress_->phase.c_str(),
                              progress_->fraction_done * 100,
                              progress_->eta_s ? (", about " + std::to_string(static_cast<long>(*progress_->eta_s)) +
                                                  " s left")
                                                     .c_str()
                                               : "");
                worker_.log(job_label(claim_) + line);
                next_log = now + std::chrono::duration_cast<clock::duration>(
                                     std::chrono::duration<double>(worker_.options_.progress_log_every_s));
            }
            wake_.wait_for(lock, std::chrono::milliseconds(50));
        }
    }

    std::optional<fs::file_time_type> checkpoint_time() const {
        std::error_code ec;
        auto t = fs::last_write_time(checkpoint_, ec);
        if (ec) return std::nullopt;
        return t;
    }

    // The engine replaces its checkpoint file by a rename, so a file opened here is always whole.
    bool upload_if_new() {
        const auto written = checkpoint_time();
        if (!written) return false;
        if (uploaded_ && *uploaded_ == *written) return true;
        const std::string label = job_label(claim_);
        try {
            // Opened once: hashed, then sent from the same file (the engine may rename a newer
            // one in its place meanwhile).
            std::ifstream in(checkpoint_, std::ios::binary);
            if (!in) throw std::runtime_error("cannot read " + checkpoint_);
            const FileDigest digest = sha256_of_stream(in);
            in.clear();
            in.seekg(0);
            const auto started = std::chrono::steady_clock::now();
            LeaseOutcome out;
            if (!worker_.report("checkpoint upload", [&] {
                    out = worker_.source_.store_checkpoint(claim_.lease_token, CheckpointUpload{in, digest});
                }))
                return false;
            if (!out.held) {
                worker_.log(label + ": checkpoint refused, " + out.reason);
                return false;
            }
            uploaded_ = written;
            char line[160];
            std::snprintf(line, sizeof line, ": checkpoint uploaded (%llu bytes, %.2f s)",
                          static_cast<unsigned long long>(digest.size_bytes),
                          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
            worker_.log(label + line);
            return true;
        } catch (const std::exception& e) {
            worker_.log(label + ": checkpoint not uploaded: " + e.what());
            uploaded_ = written;   // the same file would fail the same way; the next one is tried
            return false;
        }
    }

    void beat(const ProgressReport& report) {
        try {
            LeaseOutcome out = worker_.source_.heartbeat(claim_.lease_token, report);
            if (beats_failing_) worker_.log(job_label(claim_) + ": heartbeats get through again");
            beats_failing_ = false;
            if (!out.held) {
                lost_reason_ = out.reason;
                lease_lost_ = true;
                stop_run_ = true;   // nobody will accept this run's result
            }
        } catch (const std::exception& e) {
            // Unreachable for now: keep running; the server decides when the lease is gone.
            if (!beats_failing_) worker_.log(job_label(claim_) + ": heartbeat failed (will keep trying): " + e.what());
            beats_failing_ = true;
        }
    }

    Worker& worker_;
    Claim claim_;
    bool resumed_;
    std::string checkpoint_;
    bool upload_checkpoints_ = false;
    std::optional<fs::file_time_type> uploaded_;   // the checkpoint file's time when last handed over
    double heartbeat_every_s_;
    std::atomic<bool> stop_run_{false};
    std::atomic<bool> lease_lost_{false};
    std::string lost_reason_;
    std::mutex mutex_;
    std::condition_variable wake_;
    bool finished_ = false;
    bool beats_failing_ = false;   // heartbeat thread only
    std::optional<ProgressReport> progress_;
    std::thread thread_;
};

Worker::Worker(JobSource& source, CaseRunner runner, WorkerIdentity identity, WorkerOptions options,
               const std::atomic<bool>& stop)
    : source_(source), runner_(std::move(runner)), identity_(std::move(identity)), options_(std::move(options)),
      stop_(stop) {}

void Worker::log(const std::string& line) const {
    if (options_.log) {
        options_.log(line);
        return;
    }
    std::fprintf(stderr, "%s worker %s: %s\n", iso8601(now_unix()).c_str(), identity_.worker_id.c_str(), line.c_str());
}

void Worker::wait(double seconds) const {
    auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (!stop_.load() && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

WorkerStats Worker::run() {
    int started = 0;
    while (!stop_.load()) {
        if (options_.max_jobs > 0 && started >= options_.max_jobs) break;
        Step step = run_one();
        if (step == Step::ran) {
            ++started;
            continue;
        }
        if (step == Step::stopped) break;
        if (step == Step::drained && options_.exit_when_drained) break;
        wait(options_.idle_poll_s);
    }
    return stats_;
}

Worker::Step Worker::run_one() {
    if (stop_.load()) return Step::stopped;
    ClaimOutcome outcome;
    try {
        outcome = source_.claim(identity_);
        if (source_was_down_) log(source_.describe() + " is reachable again");
        source_was_down_ = false;
    } catch (const SourceUnavailable& e) {
        if (!source_was_down_) log("cannot claim from " + source_.describe() + " (will keep trying): " + e.what());
        source_was_down_ = true;
        return Step::idle;
    }
    if (!outcome.claim) return outcome.unfinished == 0 ? Step::drained : Step::idle;
    execute(*outcome.claim);
    return Step::ran;
}

template <class Fn>
bool Worker::report(const char* what, Fn&& call) {
    using clock = std::chrono::steady_clock;
    const clock::time_point deadline =
        clock::now() + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(options_.report_retry_s));
    double pause = 0.25;
    for (;;) {
        try {
            call();
            return true;
        } catch (const SourceUnavailable& e) {
            // A stopping worker gives up sooner; an unreported lease simply expires.
            clock::time_point limit = stop_.load() ? std::min(deadline, clock::now() + std::chrono::seconds(10)) : deadline;
            if (clock::now() + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(pause)) > limit) {
                log(std::string("giving up on ") + what + ": " + e.what());
                return false;
            }
            std::this_thread::sleep_for(std::chrono::duration<double>(pause));
            pause = std::min(pause * 2, 5.0);
        } catch (const SourceRefused& e) {
            log(std::string(what) + " refused: " + e.what());
            return false;
        }
    }
}

// A case names its meshes by hash: each is fetched from the source, checked against its hash and
// parsed here. One that cannot be had or does not verify fails the job for good
// (std::invalid_argument) with a message that names the field and the hash, never the content;
// an unreachable source is a passing fault (SourceUnavailable).
void Worker::resolve_meshes(silo::SiloCase& c) {
    for (const silo::CaseMesh& m : silo::case_meshes(c)) {
        const std::string& sha = m.mesh->sha256;
        std::optional<std::string> bytes = source_.mesh(sha);
        if (!bytes) throw std::invalid_argument(m.field + ": mesh " + sha + " is not in " + source_.describe());
        if (sha256_hex(*bytes) != sha)
            throw std::invalid_argument(m.field + ": the content stored for mesh " + sha +
                                        " does not match its SHA-256 (corrupted or altered); not run");
        try {
            m.mesh->triangles = silo::parse_mesh(*bytes, m.mesh->unit, "mesh " + sha);
        } catch (const std::runtime_error&) {
            throw std::invalid_argument(m.field + ": mesh " + sha + " is not a valid STL file");
        }
    }
}

// Packs the series folder into one ustar archive (top folder CASE_rN) and hands it to the source.
// Whatever happens here, the result still goes in: a series is never worth a job.
void Worker::hand_over_vtk(const Claim& claim, const fs::path& series_dir, const std::string& series_name) {
    const std::string label = job_label(claim);
    std::error_code ec;
    if (!fs::is_directory(series_dir, ec)) {
        log(label + ": no VTK series was written");
        return;
    }
    try {
        VtkArchive archive;
        for (const auto& entry : fs::directory_iterator(series_dir)) {
            const std::string name = entry.path().filename().string();
            if (name.rfind("particles_", 0) == 0 && entry.path().extension() == ".vtp") ++archive.snapshots;
        }
        archive.content = ustar_of_directory(series_dir, series_name);
        archive.size_bytes = archive.content.size();
        archive.sha256 = sha256_hex(archive.content);
        LeaseOutcome out;
        if (!report("VTK series", [&] { out = source_.store_vtk(claim.lease_token, archive); })) return;
        if (!out.held)
            log(label + ": VTK series refused, " + out.reason);
        else if (!out.reason.empty())
            log(label + ": VTK series not kept: " + out.reason);
        else
            log(label + ": VTK series kept (" + std::to_string(archive.size_bytes) + " bytes, " +
                std::to_string(archive.snapshots) + " snapshots)");
    } catch (const std::exception& e) {
        log(label + ": VTK series not handed over: " + e.what());
    }
}

// The job's checkpoint from the source, into `path` (whole or not at all). A checkpoint already
// here with the same hash is used as it is. One that cannot be fetched or does not match its hash
// is not used: the run goes on from a local checkpoint or from the start, which gives the same
// result, only later.
void Worker::fetch_checkpoint(const Claim& claim, const std::string& path) {
    const std::string label = job_label(claim);
    const std::string& expected = claim.checkpoint->sha256;
    {
        std::ifstream in(path, std::ios::binary);
        if (in && sha256_of_stream(in).sha256 == expected) return;
    }
    const std::string tmp = path + ".fetched";
    try {
        bool found = false;
        LeaseOutcome out = source_.fetch_checkpoint(claim.lease_token, tmp, claim.checkpoint->size_bytes, found);
        if (!out.held || !found) {
            log(label + ": the announced checkpoint could not be fetched" + (out.held ? "" : ": " + out.reason));
            return;
        }
        const FileDigest fetched = sha256_of_file(tmp);
        if (fetched.sha256 != expected) {
            std::error_code ec;
            fs::remove(tmp, ec);
            log(label + ": the fetched checkpoint does not match its SHA-256 " + expected + "; not used");
            return;
        }
        fs::rename(tmp, path);
        log(label + ": fetched its checkpoint (" + std::to_string(fetched.size_bytes) + " bytes) from " +
            source_.describe());
    } catch (const std::exception& e) {
        std::error_code ec;
        fs::remove(tmp, ec);
        log(label + ": checkpoint not fetched: " + e.what());
    }
}

void Worker::execute(const Claim& claim) {
    const std::string label = job_label(claim);
    std::string checkpoint;
    if (!options_.checkpoint_dir.empty()) {
        std::error_code ec;
        fs::create_directories(options_.checkpoint_dir, ec);
        checkpoint = (fs::path(options_.checkpoint_dir) / claim.checkpoint_name).string();
    }
    if (!checkpoint.empty() && claim.checkpoint && source_.keeps_checkpoints()) fetch_checkpoint(claim, checkpoint);
    bool resumed = !checkpoint.empty() && fs::exists(checkpoint);
    log(label + (resumed ? ": resuming from checkpoint " + checkpoint : ": started"));

    auto fail_job = [&](const std::string& error, bool deterministic) {
        LeaseOutcome out;
        report("failure report", [&] { out = source_.fail(claim.lease_token, clip(error), deterministic); });
        log(label + (deterministic ? ": failed (not retried): " : ": failed: ") + error +
            (out.held ? " -> " + out.job_state : ""));
        ++stats_.failed;
    };

    silo::SiloCase c;
    try {
        c = silo::case_from_json(claim.case_json);
    } catch (const std::exception& e) {
        fail_job(std::string("bad case: ") + e.what(), true);
        return;
    }

    JobRun run(*this, claim, resumed, checkpoint);
    silo::RunHooks hooks;
    hooks.on_progress = [&run](const silo::RunProgress& p) { run.on_progress(p); };
    hooks.progress_every_s = options_.progress_every_s;
    hooks.checkpoint_path = checkpoint;
    hooks.checkpoint_every_s = options_.checkpoint_every_s;
    hooks.stop_requested = run.stop_flag();
    const std::string series_name = c.name + "_r" + std::to_string(c.replicate);
    // A case that asks for a VTK series writes it beside its checkpoint, so that a resume continues
    // the same series (its snapshot times are in the checkpoint); it goes to the source with the
    // result. A snapshot_dir (granary run --out) keeps the files there instead.
    std::string vtk_folder;
    if (!options_.snapshot_dir.empty()) {
        hooks.snapshot_dir = (fs::path(options_.snapshot_dir) / series_name).string();
    } else if (!checkpoint.empty() && c.run.vtk_interval_s > 0) {
        vtk_folder = checkpoint + ".vtk";
        std::error_code ec;
        if (!resumed) fs::remove_all(vtk_folder, ec);   // an earlier attempt's, without a checkpoint to go on from
        hooks.snapshot_dir = (fs::path(vtk_folder) / series_name).string();
    }

    try {
        resolve_meshes(c);
        silo::SiloResult result = runner_(c, hooks);
        run.finish();
        if (run.lease_lost()) {
            log(label + ": result discarded, " + run.lost_reason());
            ++stats_.lost;
            return;
        }
        if (!vtk_folder.empty()) hand_over_vtk(claim, fs::path(vtk_folder) / series_name, series_name);
        LeaseOutcome out;
        if (!report("result", [&] { out = source_.complete(claim.lease_token, result); })) return;
        if (!out.held) {
            log(label + ": result rejected, " + out.reason);
            ++stats_.lost;
            return;
        }
        if (!checkpoint.empty()) {
            std::error_code ec;
            fs::remove(checkpoint, ec);   // done: a checkpoint would only mislead a re-run
        }
        if (!vtk_folder.empty()) {
            std::error_code ec;
            fs::remove_all(vtk_folder, ec);   // handed over with the result
        }
        log(label + ": done");
        ++stats_.completed;
    } catch (const silo::RunInterrupted&) {
        run.finish();
        if (run.lease_lost()) {
            log(label + ": stopped, " + run.lost_reason());
            ++stats_.lost;
            return;
        }
        // The checkpoint goes to the source first: the next attempt may run on another machine.
        const bool handed_over = run.upload_latest_checkpoint();
        LeaseOutcome out;
        const bool released = report("release", [&] { out = source_.release(claim.lease_token); });
        log(label + ": interrupted and checkpointed; released to the queue");
        if (handed_over && released && out.held) {
            std::error_code ec;
            fs::remove(checkpoint, ec);   // the source holds it; a copy here would only go stale
        }
        ++stats_.released;
    } catch (const std::invalid_argument& e) {   // StudyError, DataError: the case itself is bad
        run.finish();
        fail_job(e.what(), true);
    } catch (const std::exception& e) {
        run.finish();
        fail_job(e.what(), false);
    } catch (...) {
        run.finish();
        fail_job("unknown exception", false);
    }
}

}  // namespace granary::server
