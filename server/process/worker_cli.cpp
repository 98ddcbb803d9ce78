#include "process/worker_cli.hpp"

#include <atomic>
#include <cstdio>
#include <memory>

#include "jobs/http_job_source.hpp"
#include "jobs/local_job_source.hpp"
#include "process/stop_signals.hpp"
#include "store/store.hpp"

namespace granary::server {

void add_worker_options(CLI::App& app, WorkerCommandLine& w) {
    app.description(
        "Runs queued silo jobs until stopped (SIGINT/SIGTERM: checkpoint, release the job, exit 0).");
    auto* db = app.add_option("--db", w.db, "take jobs from this database file (several workers may share it)")
                   ->type_name("PATH");
    app.add_option("--server", w.server_url, "take jobs from a granary-server (default $GRANARY_SERVER)")
        ->type_name("URL")
        ->excludes(db);
    app.add_option("--token", w.token, "bearer token for --server (default $GRANARY_TOKEN)")->type_name("TOKEN");
    app.add_option("--checkpoint-dir", w.checkpoint_dir,
                   "where checkpoints go (default: next to --db, or ./granary-checkpoints)")
        ->type_name("DIR");
    cli::add_number(app, "--checkpoint-every", w.options.checkpoint_every_s, 0.01, 86400,
                    "wall seconds between checkpoints");
    cli::add_number(app, "--lease", w.queue.lease_s, 1, 86400, "lease length with --db (the server sets its own)");
    cli::add_integer(app, "--max-failures", w.queue.max_failures, 1, 1000,
                     "with --db: attempts that may fail before a job is failed");
    cli::add_integer(app, "--max-lost-attempts", w.queue.max_lost_attempts, 1, 1000,
                     "with --db: attempts whose worker vanished (lease expired) before a job is failed;\n"
                     "they do not count as failures");
    cli::add_number(app, "--retry-backoff", w.queue.retry_backoff_s, 0, 86400,
                    "with --db: seconds before the first retry, doubling");
    cli::add_number(app, "--poll", w.options.idle_poll_s, 0.01, 3600,
                    "seconds between claims when the queue is empty");
    cli::add_number(app, "--progress-every", w.options.progress_every_s, 0.05, 3600,
                    "wall seconds between progress reports");
    app.add_flag("--once", w.options.exit_when_drained,
                 "exit once no job is queued or running (a dead worker's job is waited for)");
    cli::add_integer(app, "--max-jobs", w.options.max_jobs, 0, 1'000'000'000, "exit after N jobs (0: no limit)");
    app.add_option("--worker-id", w.worker_id, "name in provenance and logs, 1-200 characters (default host:pid:random)")
        ->type_name("ID")
        ->check([](const std::string& id) {
            return id.empty() || id.size() > 200 ? std::string("must be 1-200 characters") : std::string();
        });
}

int run_worker(const std::string& program, WorkerCommandLine w, const CaseRunner& runner) {
    if (w.db.empty() && w.server_url.empty()) w.server_url = cli::env("GRANARY_SERVER").value_or("");
    if (w.db.empty() && w.server_url.empty())
        throw cli::UsageError("give --db PATH or --server URL (or set GRANARY_SERVER)", program);
    try {
        if (w.checkpoint_dir.empty())
            w.checkpoint_dir = !w.db.empty() ? checkpoint_dir_for(w.db) : "granary-checkpoints";
        w.options.checkpoint_dir = w.checkpoint_dir;
        WorkerIdentity who{w.worker_id.empty() ? make_worker_id() : w.worker_id, host_name(), engine_version()};

        std::atomic<bool> stop{false};
        StopSignals signals([&] {
            std::fprintf(stderr, "%s: stop requested; checkpointing the current job\n", program.c_str());
            stop = true;
        });
        std::unique_ptr<JobSource> source;
        if (!w.db.empty())
            source = std::make_unique<LocalJobSource>(w.db, w.queue);
        else
            source = std::make_unique<HttpJobSource>(
                w.server_url, !w.token.empty() ? w.token : cli::env("GRANARY_TOKEN").value_or(""));

        std::fprintf(stderr, "%s %s: worker %s on %s\n", program.c_str(), engine_version(), who.worker_id.c_str(),
                     source->describe().c_str());
        Worker worker(*source, runner, who, w.options, stop);
        WorkerStats stats = worker.run();
        std::fprintf(stderr, "%s: exiting: %d done, %d failed, %d released, %d lost\n", program.c_str(),
                     stats.completed, stats.failed, stats.released, stats.lost);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
        return 1;
    }
}

int run_worker_cli(const std::string& program, const std::vector<std::string>& args, const CaseRunner& runner) {
    return cli::run_guarded(program, [&] {
        CLI::App app;
        cli::apply_conventions(app, program);
        WorkerCommandLine w;
        add_worker_options(app, w);
        cli::parse(app, args);
        return run_worker(program, w, runner);
    });
}

}  // namespace granary::server
