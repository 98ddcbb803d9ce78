#pragma once
// The runs of a diagnosis stage: handed to the runner in batches of at most
// max_runs_per_batch, with progress (and an ETA from the measured time per run) reported and the
// stop request checked between batches; what each stage spent is tallied.
#include <cstdint>
#include <string>
#include <vector>

#include "diagnosis/diagnosis.hpp"

namespace granary::diagnosis {

struct StageRunner {
    const DiagnosisOptions& opt;
    const DiagnosisRunner& runner;
    const DiagnosisProgressFn& progress;
    int runs_done = 0, runs_planned = 0;
    double runner_seconds = 0.0;             // wall time inside the runner, all stages
    std::vector<StageSpend> spent;           // per stage, in the order first run

    // One result per case, in order, named as the case; a jammed run is made again with seed
    // jam_rerun_seed(seed, k), k = 1..opt.jam_reruns, until one flows (its warnings say so).
    // Throws DiagnosisCancelled when stopped, std::runtime_error when the runner returns a batch
    // of another size.
    std::vector<SiloResult> run(const std::vector<SiloCase>& cases, const std::string& stage, const std::string& message);
    void report(const std::string& stage, const std::string& message, int step_done = 0, int step_planned = 0);

  private:
    StageSpend& stage_spend(const std::string& stage);
    std::vector<SiloResult> run_batch(const std::vector<SiloCase>& batch, StageSpend& spend);
    void rerun_jammed(const std::vector<SiloCase>& batch, std::vector<SiloResult>& got, StageSpend& spend);
};

// The seed of the k-th rerun of a jammed run: far from any replicate's seed + r.
inline std::uint64_t jam_rerun_seed(std::uint64_t seed, int k) {
    return seed + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(k);
}

// Each case `replicates` times, replicate r with seed + r.
std::vector<SiloCase> replicate(const std::vector<SiloCase>& cases, int replicates, std::uint64_t seed);
// Each case once as replicate r (seed + r).
std::vector<SiloCase> as_replicate(const std::vector<SiloCase>& cases, int r, std::uint64_t seed);
// The cases with the candidate switched on at `params`.
std::vector<SiloCase> applied(const CandidateEffect& e, const std::vector<SiloCase>& cases, const std::vector<double>& p);

// Results kept per replicate ([r][case]) and laid out as replicate() orders them (case by case,
// replicates 0..R-1 within a case), which is what compare_with_measured is given.
using ReplicateRuns = std::vector<std::vector<SiloResult>>;
std::vector<SiloResult> case_major(const ReplicateRuns& runs, std::size_t replicates);
ReplicateRuns by_replicate(const std::vector<SiloResult>& case_major_results, std::size_t n_cases, std::size_t replicates);

}  // namespace granary::diagnosis
