#pragma once
// The decision: whether a candidate's held-out improvement is beyond noise and explains the
// discrepancy, and from the ranked candidates the verdict and its one-paragraph summary.
#include <map>
#include <string>
#include <vector>

#include "diagnosis/diagnosis.hpp"
#include "diagnosis/scored_points.hpp"

namespace granary::diagnosis {

// Sets significant, explained_fraction, explains and note from the held-out scores already in
// `result` (held_out_baseline, held_out_score, improvement, improvement_z); `held_out` are the
// candidate's scored held-out points.
void judge(CandidateResult& result, const ScoredPoints& held_out, const DiagnosisOptions& options);

// Ranks the candidates by improvement (the unavailable slots already in report.candidates go
// last) and sets the verdict, the causes, best_vs_second_z and the summary. `all_points`: each
// evaluated candidate's scored points over every case (score_held_out).
void conclude(DiagnosisReport& report, std::vector<CandidateResult> evaluated,
              const std::map<std::string, ScoredPoints>& all_points, const DiagnosisOptions& options);

}  // namespace granary::diagnosis
