#pragma once
// The sequential design: after the fixed stages (baseline, fit, held-out), each decision of the
// verdict is measured as a z against its threshold (Decision):
//   baseline_discrepancy  is the baseline off beyond noise?          more baseline replicates
//   held_out_improvement  does the best candidate beat noise? (while  more replicates of it on the
//                         none explains: any within the margin)       held-out cases (and of the
//                                                                     baseline where a seed lacks one)
//   best_vs_second        can the two best explaining ones be told apart?  more replicates of both
//                                                                     at their fitted points, every case
// The one closest to its threshold, if within decision_margin, gets one more replicate of the
// runs that move it; everything is rescored (the fitted points stay) and the verdict redrawn,
// until every decision is clear or the next replicate would take the diagnosis's runs past
// run_budget. A decision the verdict does not hang on (the candidates when the baseline is
// clearly within noise; the separation when fewer than two candidates explain) gets no runs.
// Replicate r always runs with seed + r, so the same inputs give the same runs.
//
// Before the fixed stages, settle_baseline() gives the baseline its agreement_replicates
// (options.hpp): a baseline within noise at fewer replicates is not yet agreement.
#include <map>
#include <string>
#include <vector>

#include "diagnosis/held_out.hpp"

namespace granary::diagnosis {

// Runs the sequential design added, per decision name and subject.
using RunsAdded = std::map<std::pair<std::string, std::string>, int>;

struct SequentialContext {
    const CaseSplit& split;
    const analysis::MeasuredDataset& measured;
    const DiagnosisOptions& opt;
    StageRunner& stages;
    Baseline& baseline;
    std::vector<CandidateState>& states;
    const std::vector<CandidateResult>& unavailable;   // the report's slots for unavailable candidates
    RunsAdded& runs_added;
};

// The ranked report from the states (copies of their results) and the unavailable slots.
void conclude_from(const std::vector<CandidateState>& states, const std::vector<CandidateResult>& unavailable,
                   const std::map<std::string, ScoredPoints>& all_points, const DiagnosisOptions& options,
                   DiagnosisReport& report);

// The baseline_discrepancy decision of the current report: the chi^2 excess over its mean, in
// units that put the threshold at discrepancy_z.
Decision baseline_decision(const DiagnosisReport& report, const CaseSplit& split, const Baseline& baseline,
                           const DiagnosisOptions& options);

// The decisions the current report's verdict hangs on.
std::vector<Decision> current_decisions(const DiagnosisReport& report, const std::vector<CandidateState>& states,
                                        const CaseSplit& split, const Baseline& baseline, const DiagnosisOptions& options);

// |z - threshold| < margin, z finite.
bool is_marginal(const Decision& d, double margin);

// Runs to add for z to reach threshold + margin under 1/sqrt(replicates) noise; -1 when z <= 0.
int runs_to_clear(const Decision& d, double margin);

// Baseline replicates, before any candidate is fitted, while the baseline is within noise and
// has fewer than agreement_replicates, or is marginal and the budget (less `reserved_runs`, the
// fixed stages still to come) allows one more. Returns true when the baseline agrees with the
// measured data: within noise, at agreement_replicates or more, and not marginal.
bool settle_baseline(const SequentialContext& context, int reserved_runs, DiagnosisReport& report);

// Adds replicates where a decision is close (see above); leaves report.decisions and
// report.sequential_stop set and the report concluded from all the runs.
void add_replicates_where_close(const SequentialContext& context, DiagnosisReport& report);

}  // namespace granary::diagnosis
