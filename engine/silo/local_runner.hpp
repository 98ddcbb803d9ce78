#pragma once
// Batches of silo cases run on this machine, a few at a time, optionally through a directory
// of runs already made.
#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "silo/engine_identity.hpp"
#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"

namespace granary::silo {

// Runs a batch of cases and returns one result per case, in order.
using BatchRunner = std::function<std::vector<SiloResult>(const std::vector<SiloCase>&)>;

// The warning that marks a run that failed (its result is not a measurement).
inline constexpr const char* kRunFailedWarning = "run failed: ";
bool is_failed_run(const SiloResult& r);

// run_silo_case on this machine, `parallel_runs` at a time (std::async), each with
// run.threads = threads_per_run (0: keep the case's). A run that throws comes back as a
// result without segregation samples, with an invalid flow fit and a "run failed: ..." warning.
BatchRunner make_local_runner(int parallel_runs = 2, int threads_per_run = 1);

struct RunCacheCounts {
    std::atomic<int> reused{0};   // results taken from the directory
    std::atomic<int> run{0};      // cases handed to the inner runner
};

// `inner` through a directory of finished runs: a case already there under the same engine
// build (its whole case JSON, seed included, and engine_build compared, not only a digest) is
// taken from it; the others are run by `inner` in one batch, and each that did not fail is
// written there (to a temporary file, then renamed: a reader never sees half a run). One file
// per run, <FNV-1a of the key>[-k].json: {"engine_build", "case", "result"}; an unreadable file
// is a miss. The directory is created if missing. Counts, if given, add up what it did.
BatchRunner make_cached_runner(BatchRunner inner, std::filesystem::path directory,
                               std::shared_ptr<RunCacheCounts> counts = nullptr,
                               std::string engine_build = engine_build_identity());

}  // namespace granary::silo
