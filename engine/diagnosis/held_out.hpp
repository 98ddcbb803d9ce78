#pragma once
// The fitted candidates on the held-out cases: each one's held-out score against the
// baseline's paired runs (AIC improvement and its noise), its judgement (verdict.hpp), its
// comparison over every case at the fitted parameters and the per-case gains.
#include <map>
#include <string>
#include <vector>

#include "diagnosis/fit.hpp"

namespace granary::diagnosis {

// Records each state's probes and fitted point, and runs every candidate that fitted the
// training cases better than the baseline on the held-out cases, fit_replicates times
// (CandidateState::fitted_training and fitted_held_out), as a step of `stage`.
void run_held_out(std::vector<CandidateState>& states, const CaseSplit& split, const Baseline& baseline,
                  const DiagnosisOptions& options, StageRunner& stages, const std::string& stage = "held_out");

// Fills each state's result from its runs at the fitted point (any number of replicates: a
// candidate with R held-out replicates is paired with the baseline's first R); returns per
// held-out candidate its scored points over every matched case at the fitted parameters (what
// two candidates are told apart by). Runs nothing: called again when replicates are added.
std::map<std::string, ScoredPoints> score_held_out(std::vector<CandidateState>& states, const CaseSplit& split,
                                                   const analysis::MeasuredDataset& measured, const Baseline& baseline,
                                                   const DiagnosisOptions& options);

// What the fitted candidate changes in one case (`after`) against the baseline's paired runs
// (`before`); near-empty samples by CompareOptions::near_empty_fraction.
CaseGain case_gain(const CaseComparison& before, const CaseComparison& after, double near_empty_fraction);

}  // namespace granary::diagnosis
