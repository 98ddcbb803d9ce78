#include "worker_cli.hpp"

#include <atomic>
#include <cstdio>
#include <memory>

#include "cli_args.hpp"
#include "http_job_source.hpp"
#include "local_job_source.hpp"
#include "stop_signals.hpp"
#include "store.hpp"

namespace granary::server {

std::string worker_usage(const std::string& program) {
    return "usage: " + program + " (--db PATH | --server URL) [options]\n"
           "Runs queued silo jobs until stopped (SIGINT/SIGTERM: checkpoint, release the job, exit 0).\n"
           "  --db PATH              take jobs from this database file (several workers may share it)\n"
           "  --server URL           take jobs from a granary-server (default $GRANARY_SERVER)\n"
           "  --token TOKEN          bearer token for --server (default $GRANARY_TOKEN)\n"
           "  --checkpoint-dir DIR   where checkpoints go (default: next to --db, or ./granary-checkpoints)\n"
           "  --checkpoint-every S   wall seconds between checkpoints (default 60)\n"
           "  --lease S              lease length with --db (default 30; the server sets its own)\n"
           "  --max-failures N       with --db: attempts that may fail before a job is failed (default 3)\n"
           "  --max-lost-attempts N  with --db: attempts whose worker vanished (lease expired) before a job\n"
           "                         is failed (default 10; not counted as failures)\n"
           "  --retry-backoff S      with --db: delay before the first retry (default 5)\n"
           "  --poll S               wait between claims when the queue is empty (default 1)\n"
           "  --progress-every S     wall seconds between progress reports (default 2)\n"
           "  --once                 exit once no job is queued or running (a dead worker's job is waited for)\n"
           "  --max-jobs N           exit after N jobs\n"
           "  --worker-id ID         name in provenance and logs (default host:pid:random)\n";
}

int run_worker_cli(const std::string& program, const std::vector<std::string>& args, const CaseRunner& runner) {
    try {
        CliArgs cli(args,
                    {"db", "server", "token", "checkpoint-dir", "checkpoint-every", "lease", "max-failures", "max-lost-attempts",
                     "retry-backoff", "poll", "max-jobs", "worker-id", "progress-every"},
                    {"once", "help"});
        if (cli.flag("help")) {
            std::printf("%s", worker_usage(program).c_str());
            return 0;
        }
        if (!cli.positionals().empty()) throw UsageError("unexpected argument '" + cli.positionals().front() + "'");
        auto db = cli.value("db");
        auto server = cli.value("server");
        if (!db && !server) server = env("GRANARY_SERVER");
        if (db && server) throw UsageError("give either --db or --server, not both");
        if (!db && !server) throw UsageError("give --db PATH or --server URL (or set GRANARY_SERVER)");

        QueueConfig queue;
        queue.lease_s = cli.number("lease", queue.lease_s, 1, 86400);
        queue.max_failures = static_cast<int>(cli.integer("max-failures", queue.max_failures, 1, 1000));
        queue.max_lost_attempts =
            static_cast<int>(cli.integer("max-lost-attempts", queue.max_lost_attempts, 1, 1000));
        queue.retry_backoff_s = cli.number("retry-backoff", queue.retry_backoff_s, 0, 86400);

        WorkerOptions options;
        options.checkpoint_every_s = cli.number("checkpoint-every", options.checkpoint_every_s, 0.01, 86400);
        options.idle_poll_s = cli.number("poll", options.idle_poll_s, 0.01, 3600);
        options.progress_every_s = cli.number("progress-every", options.progress_every_s, 0.05, 3600);
        options.exit_when_drained = cli.flag("once");
        options.max_jobs = static_cast<int>(cli.integer("max-jobs", 0, 0, 1'000'000'000));
        options.checkpoint_dir = cli.value_or("checkpoint-dir", db ? checkpoint_dir_for(*db) : "granary-checkpoints");

        WorkerIdentity who{cli.value_or("worker-id", make_worker_id()), host_name(), engine_version()};
        if (who.worker_id.empty() || who.worker_id.size() > 200) throw UsageError("--worker-id must be 1-200 characters");

        std::atomic<bool> stop{false};
        StopSignals signals([&] {
            std::fprintf(stderr, "%s: stop requested; checkpointing the current job\n", program.c_str());
            stop = true;
        });
        std::unique_ptr<JobSource> source;
        if (db)
            source = std::make_unique<LocalJobSource>(*db, queue);
        else
            source = std::make_unique<HttpJobSource>(*server, cli.value("token").value_or(env("GRANARY_TOKEN").value_or("")));

        std::fprintf(stderr, "%s %s: worker %s on %s\n", program.c_str(), engine_version(), who.worker_id.c_str(),
                     source->describe().c_str());
        Worker worker(*source, runner, who, options, stop);
        WorkerStats stats = worker.run();
        std::fprintf(stderr, "%s: exiting: %d done, %d failed, %d released, %d lost\n", program.c_str(),
                     stats.completed, stats.failed, stats.released, stats.lost);
        return 0;
    } catch (const UsageError& e) {
        std::fprintf(stderr, "%s: %s\n%s", program.c_str(), e.what(), worker_usage(program).c_str());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
        return 1;
    }
}

}  // namespace granary::server
