#pragma once
// Batches of silo cases run on this machine, a few at a time.
#include <functional>
#include <vector>

#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"

namespace granary::silo {

// Runs a batch of cases and returns one result per case, in order.
using BatchRunner = std::function<std::vector<SiloResult>(const std::vector<SiloCase>&)>;

// run_silo_case on this machine, `parallel_runs` at a time (std::async), each with
// run.threads = threads_per_run (0: keep the case's). A run that throws comes back as a
// result without segregation samples, with an invalid flow fit and a "run failed: ..." warning.
BatchRunner make_local_runner(int parallel_runs = 2, int threads_per_run = 1);

}  // namespace granary::silo
