#pragma once
// The worker loop: claim a job, run it with the injected runner while a heartbeat thread
// renews the lease and reports progress, then complete, fail or release it. A stop request
// (SIGTERM) makes the runner checkpoint and throw RunInterrupted; the job is released
// without counting a failure. Losing the lease (job cancelled or reclaimed) stops the run too.
#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

#include "jobs/job_source.hpp"
#include "silo/silo_case.hpp"
#include "silo/silo_run.hpp"

namespace granary::server {

using CaseRunner = std::function<silo::SiloResult(const silo::SiloCase&, const silo::RunHooks&)>;

struct WorkerOptions {
    std::string checkpoint_dir;           // a job checkpoints to <dir>/<Claim::checkpoint_name>
    double checkpoint_every_s = 60.0;
    std::string snapshot_dir;             // VTK snapshots of cases that ask (run.vtk_interval_s) go to
                                          // <dir>/<case>_r<replicate>/ and stay there; empty: they go
                                          // beside the checkpoint and to the source with the result
    double heartbeat_every_s = 0.0;       // 0: a quarter of the lease, or progress_every_s if sooner
    double progress_every_s = 2.0;
    double progress_log_every_s = 0.0;    // 0: no progress lines in the log
    double idle_poll_s = 1.0;             // wait between claims when the queue is empty
    bool exit_when_drained = false;       // return once no job is queued or running
    int max_jobs = 0;                     // 0: no limit
    double report_retry_s = 120.0;        // keep offering a result to an unreachable source this long
    std::function<void(const std::string&)> log;   // one line per event; default: stderr
};

struct WorkerStats {
    int completed = 0, failed = 0, released = 0, lost = 0;
};

class Worker {
public:
    Worker(JobSource& source, CaseRunner runner, WorkerIdentity identity, WorkerOptions options,
           const std::atomic<bool>& stop);

    // Runs jobs until stopped, drained (exit_when_drained) or max_jobs.
    // Throws SourceRefused when the source will not serve this worker (bad token).
    WorkerStats run();

    enum class Step { ran, idle, drained, stopped };
    Step run_one();

    const WorkerStats& stats() const { return stats_; }

private:
    class JobRun;
    void execute(const Claim& claim);
    void resolve_meshes(silo::SiloCase& c);
    void hand_over_vtk(const Claim& claim, const std::filesystem::path& series_dir, const std::string& series_name);
    template <class Fn>
    bool report(const char* what, Fn&& call);   // retries while the source is unavailable
    void wait(double seconds) const;
    void log(const std::string& line) const;

    JobSource& source_;
    CaseRunner runner_;
    WorkerIdentity identity_;
    WorkerOptions options_;
    const std::atomic<bool>& stop_;
    WorkerStats stats_;
    bool source_was_down_ = false;
};

// "host:pid:random" - unique per worker process.
std::string make_worker_id();
std::string host_name();
const char* engine_version();   // the commit of this build (version.hpp)

}  // namespace granary::server
