#pragma once
// The runs of a diagnosis stage: handed to the runner in batches of at most
// max_runs_per_batch, with progress reported and the stop request checked between batches.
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

    // One result per case, in order, named as the case. Throws DiagnosisCancelled when stopped,
    // std::runtime_error when the runner returns a batch of another size.
    std::vector<SiloResult> run(const std::vector<SiloCase>& cases, const std::string& stage, const std::string& message);
    void report(const std::string& stage, const std::string& message);
};

// Each case `replicates` times, replicate r with seed + r.
std::vector<SiloCase> replicate(const std::vector<SiloCase>& cases, int replicates, std::uint64_t seed);
// The cases with the candidate switched on at `params`.
std::vector<SiloCase> applied(const CandidateEffect& e, const std::vector<SiloCase>& cases, const std::vector<double>& p);

}  // namespace granary::diagnosis
