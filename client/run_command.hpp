#pragma once
// granary run FILE: the embedded mode. A local database file, an in-process worker, no
// server: submit (idempotently, so re-running resumes), run every job, print the results
// and write them (JSON, CSV, SVG plots, time series) into the output directory.
#include <string>
#include <vector>

#include "worker.hpp"

namespace granary::client {

int run_command(const std::vector<std::string>& args, const server::CaseRunner& runner);
// The whole file; UsageError naming it when it cannot be read.
std::string read_file(const std::string& path);
extern const char* const kRunUsage;

// Writes results.json, results.csv, segregation.csv, plots/*.svg and timeseries/*.csv.
class Backend;
void write_outputs(Backend& backend, long long study_id, const std::string& out_dir);

}  // namespace granary::client
