#pragma once
// The fit of the candidates on the training cases: one pass over the parameters, each probed
// coarsely (probe_values) and then refined (the vertex of the parabola through the best point
// and its neighbours, or a half step towards the range end beyond a best end point). Every
// point is scored against the baseline's training points; a candidate keeps its best.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "diagnosis/diagnosis.hpp"
#include "diagnosis/scored_points.hpp"
#include "diagnosis/stages.hpp"

namespace granary::diagnosis {

struct Evaluation {                       // one parameter point of one candidate on the training cases
    std::vector<double> params;
    std::string stage;
    std::vector<SiloResult> results;      // empty for the baseline point (its runs are the baseline's)
    double chi = std::numeric_limits<double>::infinity();
    std::size_t n_points = 0;
};

struct CandidateState {
    const CandidateEffect* effect = nullptr;
    CandidateResult res;
    std::vector<Evaluation> evals;
    int best = -1;                        // index into evals
    bool nested = false;
    // Runs at the fitted point, per replicate ([r][case]): the training cases (the fit's own
    // replicates, then any the sequential design adds) and the held-out cases. Empty held_out
    // runs: the candidate was not held out (no probe beat the baseline on the training cases).
    ReplicateRuns fitted_training, fitted_held_out;
};

// The baseline every candidate is judged against.
struct Baseline {
    ReplicateRuns runs;                            // [r][matched case], replicate r with seed + r
    const ModelComparison* comparison = nullptr;   // all its replicates: the spread (the report's)
    CompareOptions candidate_options;              // spread_from = comparison
    // Its first fit_replicates replicates, whose seeds the candidates' runs share (common
    // random numbers), scored on the training and on the held-out cases.
    ModelComparison paired;
    ScoredPoints training, held_out;
};

// The baseline's first `replicates` replicates, compared with the measured data with the spread
// of all of them: what a candidate run with those seeds is paired with.
ModelComparison paired_baseline(const Baseline& baseline, const CaseSplit& split,
                                const analysis::MeasuredDataset& measured, std::size_t replicates);
// The report's baseline from all of b.runs, and b's spread source, paired runs and scored points.
void score_baseline(Baseline& b, const CaseSplit& split, const analysis::MeasuredDataset& measured,
                    const DiagnosisOptions& options, DiagnosisReport& report);

// Runs the state's candidate at each of `points` on the training cases (fit_replicates each, as
// one step of `stage`) and keeps the best point; a nested candidate starts at its baseline values.
void evaluate_points(CandidateState& state, const std::vector<std::vector<double>>& points, const std::string& stage,
                     const CaseSplit& split, const analysis::MeasuredDataset& measured, const Baseline& baseline,
                     const DiagnosisOptions& options, StageRunner& stages);

// One pass over the given parameters (indices) of every state, each probed around the state's
// best point so far and refined (as above); a state without such a parameter skips it.
void fit_parameters(std::vector<CandidateState>& states, const std::vector<std::size_t>& parameters,
                    const std::string& probe_stage, const std::string& refine_stage, const CaseSplit& split,
                    const analysis::MeasuredDataset& measured, const Baseline& baseline, const DiagnosisOptions& options,
                    StageRunner& stages);

// Fits every state's candidate (every parameter, from its baseline values where it nests them);
// its evaluations and best point are left in the state.
void fit_candidates(std::vector<CandidateState>& states, const CaseSplit& split,
                    const analysis::MeasuredDataset& measured, const Baseline& baseline,
                    const DiagnosisOptions& options, StageRunner& stages);

}  // namespace granary::diagnosis
