#pragma once
// The worker command line, shared by granary-worker and "granary worker": pick a job source
// (--db or --server), run the loop, stop cleanly on SIGINT/SIGTERM.
#include <string>
#include <vector>

#include "command_line.hpp"
#include "store/queue.hpp"
#include "jobs/worker.hpp"

namespace granary::server {

// What the worker's options set; defaults are the documented ones.
struct WorkerCommandLine {
    std::string db, server_url, token, checkpoint_dir, worker_id;
    QueueConfig queue;      // with --db
    WorkerOptions options;
};

// The worker's options on `app` (granary-worker itself, or granary's "worker" subcommand).
void add_worker_options(CLI::App& app, WorkerCommandLine& w);

// Runs the worker the parsed options describe. Returns the process exit code: 0 clean stop, 1
// error; throws cli::UsageError for a wrong combination (--db with --server, neither).
int run_worker(const std::string& program, WorkerCommandLine w, const CaseRunner& runner);

// The whole command line (args without the program name): parse, then run_worker. Returns the
// exit code, 2 for a usage error.
int run_worker_cli(const std::string& program, const std::vector<std::string>& args, const CaseRunner& runner);

}  // namespace granary::server
