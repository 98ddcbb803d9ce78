#pragma once
// Measured data in, cause out. Each candidate cause (candidate_effects.hpp) is fitted to the
// training cases with a few runs (fit.hpp: a coarse probe of each parameter, one pass per
// parameter, then refinement: the vertex of the parabola through the best point and its
// neighbours, or a half step towards the range end beyond a best end point), then scored on the
// held-out cases. Candidates are ranked by held-out improvement over the baseline, penalised
// for parameters (chi-square with the replicate spread as the error model, comparison.hpp, + 2
// per parameter). Where a decision of the verdict is close to its threshold, replicates are
// added within a run budget (sequential.hpp); then the best candidate is tried together with a
// second (two_causes.hpp). The report (verdict.hpp) names the cause, or two causes that cannot be
// told apart, or two causes together, or says there is no significant discrepancy, and which
// decisions stayed marginal. JSON, text and plots: report.hpp.
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/information_criterion.hpp"
#include "analysis/measured_data.hpp"
#include "diagnosis/candidate_effects.hpp"
#include "diagnosis/comparison.hpp"
#include "diagnosis/options.hpp"
#include "silo/local_runner.hpp"

namespace granary::diagnosis {

// Runs a batch of cases and returns one result per case, in order. The diagnosis hands over
// each stage's runs as one batch (at most DiagnosisOptions::max_runs_per_batch). A run that
// fails may come back as a result without segregation samples and with an invalid flow fit
// (silo::make_local_runner does that, with a warning); the model is then unscorable where it failed.
using DiagnosisRunner = silo::BatchRunner;

struct DiagnosisProgress {
    std::string stage;                   // "baseline", "fit", "refine", "held_out", "replicates", "done"
    std::string message;
    int runs_done = 0;
    int runs_planned = 0;                // estimate; grows if refinements or replicates are added
    double fraction = 0.0;               // runs_done / runs_planned
    int stage_runs_done = 0;             // of the current step of the stage (one hand-over of runs)
    int stage_runs_planned = 0;
    // Measured wall time per run so far (the runner's batches), and the time left at that rate:
    // of the diagnosis ((runs_planned - runs_done) x it) and of the current step of the stage;
    // NaN until a batch has been timed.
    double seconds_per_run = std::numeric_limits<double>::quiet_NaN();
    double eta_seconds = std::numeric_limits<double>::quiet_NaN();
    double stage_eta_seconds = std::numeric_limits<double>::quiet_NaN();
};
using DiagnosisProgressFn = std::function<void(const DiagnosisProgress&)>;

struct DiagnosisCancelled : std::runtime_error {
    DiagnosisCancelled() : std::runtime_error("diagnosis cancelled") {}
};
enum class Verdict {
    no_significant_discrepancy,   // the baseline agrees with the data within noise, or nothing beats noise
    cause_named,                  // one candidate explains the discrepancy beyond noise
    cannot_tell_apart,            // two candidates explain it, and the data cannot separate them
    causes_together,              // two candidates switched on together explain it, and beat each alone
    unexplained,                  // the baseline is significantly off and no candidate explains it
                                  // (none beats noise, or the best only removes a small part)
};
std::string verdict_name(Verdict v);   // "no_significant_discrepancy", "cause_named", ...

struct FitProbe {
    std::vector<double> parameters;
    std::string stage;                   // "baseline", "probe", "refine"
    double training_chi_square = 0.0;    // inf when the model failed where the data have points
    std::size_t n_points = 0;
    int runs = 0;
};

// A near-empty fines-ratio sample of a case gain: its residual before and after.
struct NearEmptyGain {
    double x = 0.0, mass_share = 0.0, measured = 0.0;
    double residual_before = 0.0, residual_after = 0.0;
};

struct CaseGain {                        // before = baseline (the paired runs), after = fitted candidate
    std::string case_name;
    bool held_out = false;
    bool has_fines_ratio = false;
    // The headline: RMSE weighted by sample mass share, both sides over the same shares (at each
    // point the smaller of the two models'), near-empty samples apart (comparison.hpp, Figures).
    double weighted_rmse_before = 0.0, weighted_rmse_after = 0.0;
    std::size_t weighted_points = 0;
    std::vector<NearEmptyGain> near_empty;
    // Thesis eq. 7.1-7.2, every sample alike.
    double rmse_before = 0.0, nrmse_before = 0.0, rmse_after = 0.0, nrmse_after = 0.0;
    bool has_flow_rate = false;
    double flow_relative_error_before = 0.0, flow_relative_error_after = 0.0;
    double chi_square_before = 0.0, chi_square_after = 0.0;
    std::size_t n_points = 0;            // scored points of the case (before)
    double misfit_before = 0.0, misfit_after = 0.0;   // chi^2 / n: the noise-weighted misfit the decisions use
};

struct CandidateResult {
    std::string name, title;
    bool evaluated = false;              // fitted and scored
    std::string note;                    // why not evaluated, or what the fit found
    std::vector<ParameterSpec> parameters;
    std::optional<std::vector<double>> baseline_parameters;   // nullopt: family does not nest the baseline
    std::vector<double> fitted;
    std::vector<FitProbe> probes;        // every point tried on the training cases, in order
    // aic = chi^2 + 2 k (k = 0 for the baseline, scored with the paired runs)
    analysis::ModelScore held_out_baseline, held_out_score;
    double improvement = 0.0;            // held_out_baseline.aic - held_out_score.aic
    double improvement_noise = 0.0;      // its standard deviation if the candidate were no better
    double improvement_z = 0.0;          // improvement / improvement_noise
    bool significant = false;            // improvement > 2 and improvement_z > options.improvement_z
    // Share of the baseline's held-out excess misfit (chi^2 - n) the candidate removes; NaN when
    // the baseline has none there.
    double explained_fraction = 0.0;
    // significant, and the candidate either leaves a held-out misfit within noise or removes at
    // least options.min_explained_fraction of the excess: only such a candidate is named a cause
    // (a significant but small partial improvement is reported, not named).
    bool explains = false;
    int rank = 0;                        // 1 = best among the evaluated; 0 = not evaluated
    int runs = 0;
    std::optional<ModelComparison> fitted_comparison;   // all cases at the fitted parameters
    std::vector<CaseGain> gains;
};

// A decision of the verdict and how far it is from its threshold. z is measured in the units of
// its threshold: the baseline's chi^2 excess scaled so that its threshold maps to discrepancy_z,
// the best candidate's improvement_z, best_vs_second_z.
struct Decision {
    std::string name;                    // "baseline_discrepancy", "held_out_improvement", "best_vs_second",
                                         // "pair_vs_best" (two_causes.hpp)
    std::string subject;                 // "baseline", the candidate, or "first vs second"
    double z = 0.0, threshold = 0.0;
    bool marginal = false;               // |z - threshold| < decision_margin (at the end)
    int replicates = 0;                  // replicates its z rests on
    int runs_per_replicate = 0;          // runs one more replicate costs
    int runs_added = 0;                  // replicates added for it by the sequential design, in runs
    // Estimated further runs for z to reach threshold + decision_margin if its noise scales as
    // 1 / sqrt(replicates) and the signal stays; -1 when z <= 0 (more runs would not clear it).
    int runs_to_clear = 0;
};

struct StageSpend {                      // what one stage of the diagnosis cost
    std::string stage;
    int runs = 0;                        // jam reruns included
    double wall_seconds = 0.0;           // time in the runner
    int jam_reruns = 0;                  // runs made again with another seed after a jam
};

struct DiagnosisReport {
    Verdict verdict = Verdict::no_significant_discrepancy;
    std::vector<std::string> causes;     // 0, 1 or 2 candidate names (2: cannot_tell_apart, causes_together)
    std::string summary;                 // one paragraph
    std::vector<std::string> training_cases, held_out_cases;
    ModelComparison baseline;            // what the model gets wrong (all cases)
    std::vector<CandidateResult> candidates;   // ranked first, then the unevaluated
    // Separation of the two best explaining candidates: AIC difference over all cases (training and
    // held-out, both fitted on the same training cases) / its noise; below options.distinguish_z
    // the verdict is cannot_tell_apart.
    double best_vs_second_z = 0.0;
    // The best candidate and a partner switched on together (two_causes.hpp), when tried: named
    // "a+b", scored like a candidate (rank 0); pair_vs_best_z is its AIC gain over the best single
    // candidate over every case / its noise (NaN when not tried).
    std::optional<CandidateResult> pair;
    double pair_vs_best_z = std::numeric_limits<double>::quiet_NaN();
    // The decisions, after the sequential design (sequential.hpp) and why it stopped:
    // "every decision is clear", "the run budget is spent", "the fixed stages spent the run budget".
    std::vector<Decision> decisions;
    std::string sequential_stop;
    std::vector<StageSpend> stages;      // in the order first run
    int runs = 0;
    // Of runs, those the runner took from runs it already had (made by an earlier diagnosis,
    // same case, seed and engine build) instead of running them again; set by the runner's owner.
    int runs_reused = 0;
    double wall_seconds = 0.0;
    nlohmann::json options;              // the options used: options_to_json
    std::vector<std::string> warnings;
};

// The matched cases (one per mixture, in order) split into training and held-out ones.
struct CaseSplit {
    std::vector<SiloCase> matched, training, held_out;
    std::set<std::string> training_names, held_out_names;
    std::vector<std::string> warnings;   // cases that match no measured mixture, left out
};
// Throws DiagnosisError: "measured" when fewer than two cases match measured mixtures (one to
// fit, one to hold out), "/held_out_cases/N" for a name that is no matched case,
// "/held_out_cases" when the split leaves no training or no held-out case.
CaseSplit split_cases(const std::vector<SiloCase>& baseline_cases, const analysis::MeasuredDataset& measured,
                      const DiagnosisOptions& options);

// baseline_cases: one per mixture (repeated names count once; replicates are made here with
// options.seed). Runs nothing before the options (check_options) and the case split
// (split_cases) have passed: both throw DiagnosisError; DiagnosisCancelled when stopped.
DiagnosisReport diagnose(const std::vector<SiloCase>& baseline_cases, const analysis::MeasuredDataset& measured,
                         const DiagnosisOptions& options, const DiagnosisRunner& runner,
                         const DiagnosisProgressFn& progress = {});

}  // namespace granary::diagnosis
