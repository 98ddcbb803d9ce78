#pragma once
// The fitted candidates on the held-out cases: each one's held-out score against the
// baseline's paired runs (AIC improvement and its noise), its judgement (verdict.hpp), its
// comparison over every case at the fitted parameters and the per-case gains.
#include <map>
#include <string>
#include <vector>

#include "diagnosis/fit.hpp"

namespace granary::diagnosis {

// Fills each state's result; returns per evaluated candidate its scored points over every
// matched case at the fitted parameters (what two candidates are told apart by).
std::map<std::string, ScoredPoints> score_held_out(std::vector<CandidateState>& states, const CaseSplit& split,
                                                   const analysis::MeasuredDataset& measured, const Baseline& baseline,
                                                   const DiagnosisOptions& options, StageRunner& stages);

}  // namespace granary::diagnosis
