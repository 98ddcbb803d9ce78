#pragma once
// The worker command line, shared by granary-worker and "granary worker": pick a job source
// (--db or --server), run the loop, stop cleanly on SIGINT/SIGTERM.
#include <string>
#include <vector>

#include "worker.hpp"

namespace granary::server {

// Returns the process exit code: 0 clean stop, 1 error, 2 usage error.
int run_worker_cli(const std::string& program, const std::vector<std::string>& args, const CaseRunner& runner);

std::string worker_usage(const std::string& program);

}  // namespace granary::server
