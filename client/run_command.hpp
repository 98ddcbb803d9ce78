#pragma once
// granary run FILE: the embedded mode. A local database file, an in-process worker, no
// server: submit (idempotently, so re-running resumes), run every job, print the results
// and write them (JSON, CSV, SVG plots, time series) into the output directory.
#include <string>

#include "command_line.hpp"
#include "store/queue.hpp"
#include "catalog/study_catalog.hpp"
#include "jobs/worker.hpp"

namespace granary::client {

struct RunCommandLine {
    std::string file, db = "granary.db", out_dir = "results";
    bool fresh = false;
    server::QueueConfig queue;
    server::WorkerOptions options;
    server::SubmitPolicy policy;   // its cost limit (--max-particle-steps)
};

// "granary run"'s arguments and options on its subcommand.
void add_run_options(CLI::App& run, RunCommandLine& r);
int run_command(const RunCommandLine& r, const server::CaseRunner& runner);
// The whole file; cli::UsageError naming it when it cannot be read.
std::string read_file(const std::string& path);

// Writes results.json, results.csv, segregation.csv, plots/*.svg and timeseries/*.csv.
class Backend;
void write_outputs(Backend& backend, long long study_id, const std::string& out_dir);

}  // namespace granary::client
