#pragma once
// Measured data in, cause out.
//
// 1. What the model gets wrong (compare_with_measured): per case and overall, the RMSE and NRMSE
//    of phi_F/phi_F0 (thesis eq. 7.1-7.2), the flow-rate error and the residual by region (early
//    excess, middle retention, final rise: size and position), each judged against the spread
//    between replicate simulations (seeds), so that noise is not called an error; SVG plots.
// 2. Diagnosis (diagnose): each candidate cause (candidate_effects.hpp) is fitted to the
//    training cases with a few runs (a coarse probe of each parameter, one pass per parameter,
//    then refinement: the vertex of the parabola through the best point and its neighbours, or a
//    half step towards the range end beyond a best end point), then scored on the held-out cases.
//    Candidates are
//    ranked by held-out improvement over the baseline, penalised for parameters (chi-square with
//    the replicate spread as the error model, + 2 per parameter). The report names the cause,
//    or two causes that cannot be told apart, or says there is no significant discrepancy.
//
// Error model. At a measured point i, s_i is the standard deviation of ONE simulated run across
// seeds (from the baseline's replicates; pooled, see below). A model evaluated with R replicates
// predicts their mean, whose noise is s_i^2 / R. The measurement has its own noise: y_err_i^2
// when the data give error bars, otherwise the lab run is taken to scatter like one simulated
// run (s_i^2), divided by the number of repetitions averaged (flow rate, porosity; when the
// repetitions scatter more than that, their own standard error is taken instead). So
//     sigma_i^2 = s_i^2 / R + m_i^2,   chi^2 = sum (sim_i - meas_i)^2 / sigma_i^2
// (with a cap on single fines-ratio points, CompareOptions::robust_k).
// Replicate spreads from 2-4 seeds are noisy, so they are pooled: a fines-ratio point's variance
// is the mean of its own and its region's (early, middle, final); the flow rate's relative spread and
// the porosity's spread are shrunk half-way to their averages over the cases. Floors keep sigma
// away from zero (CompareOptions). What noise remains in an estimated variance (nu effective
// degrees of freedom: 4 / (1/nu_own + 1/nu_pooled) for a half-way mix) would make chi^2 too
// large on average (E[1/s^2] > 1/E[s^2]) and its tails heavier; so sigma^2 is multiplied by
// nu / (nu - 2), and the thresholds use the heavier spread: a chi^2 threshold is the quantile of
// a scaled chi^2 with mean n and variance sum 2 (nu_i - 1) / (nu_i - 4) (the normalised F(1, nu)
// variance), the noise of a chi^2 difference is multiplied by sqrt((nu - 2) / (nu - 4)).
//
// Scored quantities: fines_ratio points, the flow rate (measured flow_rate rows averaged, else
// fitted to the measured discharged_mass curve as the lab does, thesis Figure 3.3) and the
// porosity. The discharged-mass curve is compared (RMSE) but not scored: its cumulative points
// are far from independent and would swamp the score.
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/information_criterion.hpp"
#include "analysis/measured_data.hpp"
#include "analysis/metrics.hpp"
#include "diagnosis/candidate_effects.hpp"
#include "silo/local_runner.hpp"
#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"

namespace granary::diagnosis {

using silo::SiloCase;
using silo::SiloResult;

// ===================================================================================== compare

struct CurveComparison {               // one measured curve vs the mean of the replicates
    std::vector<double> x, measured;
    std::vector<double> measured_err;    // the data's y_err, empty when none was given
    std::vector<double> simulated_mean;  // mean over replicates, interpolated at the measured x
    std::vector<double> replicate_std;   // s_i: spread of one run's curve at the measured x (pooled)
    // Spread of one run's raw samples about the other runs' mean curve (leave-one-out, pooled;
    // fines ratio only, else empty). Interpolating a run at the measured x averages neighbouring
    // samples and hides part of their scatter, which a measured sample does not have: this is
    // the noise taken for a measured point without error bars.
    std::vector<double> sample_std;
    std::vector<double> measured_noise;  // m_i: y_err_i if given, else sample_std_i (replicate_std_i)
    std::vector<double> spread_dof;      // effective degrees of freedom nu_i of the estimated spread
    std::vector<double> sigma;           // sqrt(c_i (s_i^2 / R + m_i^2)), c_i = nu_i / (nu_i - 2)
    std::vector<double> residual;        // simulated_mean - measured
    analysis::CurveError error;          // eq. 7.1-7.2 of simulated_mean vs measured
    double noise_rmse = 0.0;             // RMSE noise alone would give: sqrt(mean sigma_i^2)
    double chi_square = 0.0;             // NaN when the curve is not scored
    double chi_square_threshold = 0.0;   // its (1 - p) quantile for n points (p of CompareOptions, heavier tails above)
    bool significant = false;            // chi_square > chi_square_threshold
};

struct ScalarComparison {              // flow rate or porosity of one case
    bool present = false;                // measured and simulated both available
    std::string source;                  // "flow_rate rows", "fit of discharged_mass", "porosity rows"
    double measured = 0.0;               // mean of the measured repetitions
    int measured_repetitions = 0;
    double measured_noise = 0.0;         // m (see above): y_err, else max(s / sqrt(n), the repetitions' standard error)
    double simulated_mean = 0.0;
    int simulated_runs = 0;              // replicates that gave a value
    double replicate_std = 0.0;          // s (pooled)
    double spread_dof = 0.0;             // effective degrees of freedom of s
    double sigma = 0.0;
    double residual = 0.0;               // simulated - measured
    double relative_error = 0.0;         // residual / measured
    double z = 0.0;                      // residual / sigma
    bool significant = false;            // |z| > 2
};

struct CaseComparison {
    std::string case_name, mixture;
    double diameter_ratio = 0.0, fines_fraction = 0.0;
    int replicates = 0;                  // results given for the case
    std::optional<CurveComparison> fines_ratio;
    std::optional<analysis::RegionResiduals> regions;   // of fines_ratio, sigma as the spread
    std::optional<CurveComparison> discharged_mass;     // compared, never scored
    ScalarComparison flow_rate, porosity;
    double chi_square = 0.0;             // over the scored points of this case
    std::size_t n_points = 0;
    std::vector<std::string> notes;
};

struct ModelComparison {
    std::string label;                   // "baseline" or a candidate name
    std::vector<CaseComparison> cases;   // the cases that matched a measured mixture
    std::vector<std::string> unmatched_cases;   // no measured mixture with their DR and fines fraction
    // Over all cases: eq. 7.1-7.2 over every fines-ratio point; rms relative flow-rate error.
    analysis::CurveError fines_ratio_overall;
    double fines_ratio_noise_rmse = 0.0;
    double flow_rate_rms_relative_error = 0.0;
    std::size_t flow_rate_cases = 0;
    double chi_square = 0.0;
    std::size_t n_points = 0;
    double chi_square_threshold = 0.0;   // (1 - p) quantile of chi^2(n_points)
    bool discrepancy_significant = false;   // chi_square > chi_square_threshold
    std::vector<std::string> notes;
};

struct CompareOptions {
    double match_tolerance = 1e-6;       // for analysis::match_case
    double early_end = 0.2, final_start = 0.8;   // region bounds in M/M0
    double discrepancy_z = 2.326;        // one-sided normal quantile of p (2.326: p = 1 %)
    // A fines-ratio point adds min(z^2, robust_k^2) to chi^2 (0: plain chi^2): a trolley sample
    // holds few grains at small scale and scatters with heavy tails (a clump of fines leaving
    // together, the last sample of a run), so one sample counts at most as a 3-sigma deviation.
    // Flow rate and porosity add z^2.
    double robust_k = 3.0;
    double min_fines_ratio_std = 0.02;   // floors on the replicate spread s
    double min_flow_relative_std = 0.01;
    double min_porosity_std = 0.002;
    // When set, the replicate spread s is taken from this comparison (the baseline's, same
    // measured data) instead of being estimated from the results; needed when the results have
    // fewer than 2 replicates, and what makes the candidates' scores comparable.
    const ModelComparison* spread_from = nullptr;
};

// `cases`: one per case (repeated names, e.g. a study's replicates, count once); `results`:
// any number per case, matched by SiloResult::case_name. Cases are matched to the measured
// mixtures by diameter ratio and fines fraction. Throws std::invalid_argument when no case
// matches or results name no known case.
ModelComparison compare_with_measured(const std::vector<SiloCase>& cases, const std::vector<SiloResult>& results,
                                      const analysis::MeasuredDataset& measured, const CompareOptions& options = {});

// SVG plots (analysis::render_svg). `after`: the same case under a fitted candidate, overlaid.
std::string svg_fines_ratio(const CaseComparison& before, const CaseComparison* after = nullptr,
                            const std::string& after_label = "fitted");
std::string svg_residuals(const CaseComparison& before, const CaseComparison* after = nullptr,
                          const std::string& after_label = "fitted");
std::string svg_flow_rate(const ModelComparison& before, const ModelComparison* after = nullptr,
                          const std::string& after_label = "fitted");

nlohmann::json to_json(const ModelComparison& comparison);
std::string to_text(const ModelComparison& comparison);

// =================================================================================== diagnose

// Runs a batch of cases and returns one result per case, in order. The diagnosis hands over
// each stage's runs as one batch (at most DiagnosisOptions::max_runs_per_batch). A run that
// fails may come back as a result without segregation samples and with an invalid flow fit
// (silo::make_local_runner does that, with a warning); the model is then unscorable where it failed.
using DiagnosisRunner = silo::BatchRunner;

struct DiagnosisProgress {
    std::string stage;                   // "baseline", "fit", "refine", "held_out", "done"
    std::string message;
    int runs_done = 0;
    int runs_planned = 0;                // estimate; grows if refinements are added
    double fraction = 0.0;               // runs_done / runs_planned
};
using DiagnosisProgressFn = std::function<void(const DiagnosisProgress&)>;

struct DiagnosisCancelled : std::runtime_error {
    DiagnosisCancelled() : std::runtime_error("diagnosis cancelled") {}
};

struct DiagnosisOptions {
    std::vector<CandidateEffect> registry;     // empty: default_candidates()
    std::vector<std::string> candidates;       // names to evaluate; empty: every available one
    std::vector<std::string> held_out_cases;   // case names; empty: every second matched case
                                               // (2nd, 4th, ...) is held out, the rest train
    int baseline_replicates = 4;               // >= 2: the error model comes from their spread
    // Per probe and per held-out evaluation; <= baseline_replicates. A candidate's replicate r
    // runs with the seed of the baseline's replicate r and is scored against the baseline's
    // first fit_replicates runs (common random numbers: a paired comparison).
    int fit_replicates = 2;
    int probes_per_parameter = 2;
    int refine_steps = 1;                      // parabolic refinements per parameter (0: grid only)
    std::uint64_t seed = 1;                    // replicate r runs with seed + r, for every model
    double improvement_z = 2.326;              // held-out improvement must exceed z x its noise
    double distinguish_z = 2.0;                // best vs runner-up: below this they are not told apart
    double min_explained_fraction = 0.5;       // see CandidateResult::explains
    int max_runs_per_batch = 0;                // 0: a stage's runs in one batch
    CompareOptions compare;                    // spread_from is set by the diagnosis
    const std::atomic<bool>* stop_requested = nullptr;   // checked between batches
};

enum class Verdict {
    no_significant_discrepancy,   // the baseline agrees with the data within noise, or nothing beats noise
    cause_named,                  // one candidate explains the discrepancy beyond noise
    cannot_tell_apart,            // two candidates explain it, and the data cannot separate them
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

struct CaseGain {                        // before = baseline (the paired runs), after = fitted candidate
    std::string case_name;
    bool held_out = false;
    bool has_fines_ratio = false;
    double rmse_before = 0.0, nrmse_before = 0.0, rmse_after = 0.0, nrmse_after = 0.0;
    bool has_flow_rate = false;
    double flow_relative_error_before = 0.0, flow_relative_error_after = 0.0;
    double chi_square_before = 0.0, chi_square_after = 0.0;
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

struct DiagnosisReport {
    Verdict verdict = Verdict::no_significant_discrepancy;
    std::vector<std::string> causes;     // 0, 1 or 2 candidate names
    std::string summary;                 // one paragraph
    std::vector<std::string> training_cases, held_out_cases;
    ModelComparison baseline;            // what the model gets wrong (all cases)
    std::vector<CandidateResult> candidates;   // ranked first, then the unevaluated
    // Separation of the two best explaining candidates: AIC difference over all cases (training and
    // held-out, both fitted on the same training cases) / its noise; below options.distinguish_z
    // the verdict is cannot_tell_apart.
    double best_vs_second_z = 0.0;
    int runs = 0;
    double wall_seconds = 0.0;
    nlohmann::json options;              // the options used (without the registry's functions)
    std::vector<std::string> warnings;
};

// baseline_cases: one per mixture (repeated names count once; replicates are made here with
// options.seed). Throws std::invalid_argument for bad options, no matched case, fewer than two
// matched cases (nothing to hold out) or an unknown candidate; DiagnosisCancelled when stopped.
DiagnosisReport diagnose(const std::vector<SiloCase>& baseline_cases, const analysis::MeasuredDataset& measured,
                         const DiagnosisOptions& options, const DiagnosisRunner& runner,
                         const DiagnosisProgressFn& progress = {});

nlohmann::json to_json(const DiagnosisReport& report);
std::string to_text(const DiagnosisReport& report);

// File name -> SVG: per case "<case>_fines_ratio.svg" and "<case>_residuals.svg" (baseline, and
// the first named cause overlaid when there is one) and "flow_rate.svg".
std::map<std::string, std::string> diagnosis_plots(const DiagnosisReport& report);

}  // namespace granary::diagnosis
