#pragma once
// The sequential design: after the fixed stages (baseline, fit, held-out), each decision of the
// verdict is measured as a z against its threshold (Decision):
//   baseline_discrepancy  is the baseline off beyond noise?          more baseline replicates
//   held_out_improvement  does the best candidate beat noise?         more replicates of it on the
//                                                                     held-out cases (and of the
//                                                                     baseline where a seed lacks one)
//   best_vs_second        can the two best explaining ones be told apart?  more replicates of both
//                                                                     at their fitted points, every case
// The one closest to its threshold, if within decision_margin, gets one more replicate of the
// runs that move it; everything is rescored (the fitted points stay) and the verdict redrawn,
// until every decision is clear or the next replicate would take the diagnosis's runs past
// run_budget. A decision the verdict does not hang on (the candidates when the baseline is
// clearly within noise; the separation when fewer than two candidates explain) gets no runs.
// Replicate r always runs with seed + r, so the same inputs give the same runs.
#include <map>
#include <string>
#include <vector>

#include "diagnosis/held_out.hpp"

namespace granary::diagnosis {

struct SequentialContext {
    const CaseSplit& split;
    const analysis::MeasuredDataset& measured;
    const DiagnosisOptions& opt;
    StageRunner& stages;
    Baseline& baseline;
    std::vector<CandidateState>& states;
    const std::vector<CandidateResult>& unavailable;   // the report's slots for unavailable candidates
};

// The ranked report from the states (copies of their results) and the unavailable slots.
void conclude_from(const std::vector<CandidateState>& states, const std::vector<CandidateResult>& unavailable,
                   const std::map<std::string, ScoredPoints>& all_points, const DiagnosisOptions& options,
                   DiagnosisReport& report);

// The decisions the current report's verdict hangs on.
std::vector<Decision> current_decisions(const DiagnosisReport& report, const std::vector<CandidateState>& states,
                                        const CaseSplit& split, const Baseline& baseline, const DiagnosisOptions& options);

// |z - threshold| < margin, z finite.
bool is_marginal(const Decision& d, double margin);

// Runs to add for z to reach threshold + margin under 1/sqrt(replicates) noise; -1 when z <= 0.
int runs_to_clear(const Decision& d, double margin);

// Adds replicates where a decision is close (see above); leaves report.decisions and
// report.sequential_stop set and the report concluded from all the runs.
void add_replicates_where_close(const SequentialContext& context, DiagnosisReport& report);

}  // namespace granary::diagnosis
