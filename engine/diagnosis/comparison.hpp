#pragma once
// What a model gets wrong (compare_with_measured): per case and overall, the RMSE and NRMSE of
// phi_F/phi_F0 (thesis eq. 7.1-7.2), the flow-rate error and the residual by region (early
// excess, middle retention, final rise: size and position), each judged against the spread
// between replicate simulations (seeds), so that noise is not called an error.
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
// Neighbouring trolley samples of one run are correlated (a clump of fines spreads over two
// samples; one run's flow pulses). With rho the lag-1 autocorrelation of a run's samples about the
// others' mean (residual_autocorrelation, clipped to [0, 0.9]), a curve of n points carries the
// evidence of n_eff = n (1 - rho) / (1 + rho) independent ones. CompareOptions::
// count_correlated_samples scales a fines-ratio point's chi^2 term and its share of the threshold's
// mean and variance by n_eff / n (evidence_fraction), in the comparison and in every score built
// on it (scored_points.hpp). It is off by default: on the twin fixture (tests/diagnosis: two
// mixtures, 4 runs each, 10 samples per run, three seed sets) rho is -0.11 to +0.16, mean -0.02,
// so a run's neighbouring samples are as good as independent there. What does correlate there is
// the residual of neighbouring measured points when the measured series merges several discharges
// (lag-1 0.09-0.53): points at nearly the same M/M0 share the simulated mean's own noise
// (s^2 / R of sigma^2); that covariance is not modelled.
//
// Scored quantities: fines_ratio points, the flow rate (measured flow_rate rows averaged, else
// fitted to the measured discharged_mass curve as the lab does, thesis Figure 3.3) and the
// porosity. The discharged-mass curve is compared (RMSE) but not scored: its cumulative points
// are far from independent and would swamp the score.
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "analysis/measured_data.hpp"
#include "analysis/metrics.hpp"
#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"

namespace granary::diagnosis {

using silo::SiloCase;
using silo::SiloResult;

// A fines-ratio sample whose mass share is below the near-empty fraction of the median.
struct NearEmptySample {
    double x = 0.0;                      // measured M/M0
    double mass_share = 0.0;             // the share used (see mass_weighted_error)
    double measured = 0.0, simulated = 0.0, residual = 0.0;
};

// RMSE of the residuals weighted by sample mass share, over the samples that are not near-empty.
struct MassWeightedError {
    double rmse = 0.0;                   // sqrt(sum w_i r_i^2 / sum w_i) over the samples kept; NaN when none
    std::size_t n_points = 0;            // samples kept
    double kept_share = 0.0;             // sum of their mass shares
    double median_share = 0.0;           // median mass share over the curve's points
    std::vector<NearEmptySample> near_empty;   // the samples left out, in order of x
};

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
    // Fines ratio: lag-1 autocorrelation of those leave-one-out deviations along each run's samples
    // (each standardised by its region's rms), pooled over the runs; NaN when not estimated.
    double residual_autocorrelation = std::numeric_limits<double>::quiet_NaN();
    // n_eff / n: the weight of each point's chi^2 term (1 unless count_correlated_samples).
    double evidence_fraction = 1.0;
    std::vector<double> measured_noise;  // m_i: y_err_i if given, else sample_std_i (replicate_std_i)
    std::vector<double> spread_dof;      // effective degrees of freedom nu_i of the estimated spread
    std::vector<double> sigma;           // sqrt(c_i (s_i^2 / R + m_i^2)), c_i = nu_i / (nu_i - 2)
    std::vector<double> residual;        // simulated_mean - measured
    // Fines ratio only, else empty: mass share of the simulated samples each point is read from
    // (their steps in M/M0, weighted as the interpolation weighs them; mean over the runs).
    std::vector<double> mass_share;
    MassWeightedError weighted;          // fines ratio: the headline figure, over mass_share
    analysis::CurveError error;          // eq. 7.1-7.2 of simulated_mean vs measured (every point alike)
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
    double effective_points = 0.0;       // n_points with the fines ratio's counted by evidence_fraction
    std::vector<std::string> notes;
};

struct ModelComparison {
    std::string label;                   // "baseline" or a candidate name
    std::vector<CaseComparison> cases;   // the cases that matched a measured mixture
    std::vector<std::string> unmatched_cases;   // no measured mixture with their DR and fines fraction
    // Over all cases: eq. 7.1-7.2 over every fines-ratio point; rms relative flow-rate error.
    analysis::CurveError fines_ratio_overall;
    // Over all cases, each case's samples weighted by mass share (near-empty ones left out, and
    // counted apart); the headline fines-ratio figure.
    double fines_ratio_weighted_rmse = 0.0;
    std::size_t fines_ratio_weighted_points = 0, fines_ratio_near_empty = 0;
    double fines_ratio_noise_rmse = 0.0;
    double flow_rate_rms_relative_error = 0.0;
    std::size_t flow_rate_cases = 0;
    double chi_square = 0.0;
    std::size_t n_points = 0;
    double effective_points = 0.0;       // the mean of chi_square under noise: n_points, or less (count_correlated_samples)
    double chi_square_threshold = 0.0;   // (1 - p) quantile of chi^2(effective_points)
    bool discrepancy_significant = false;   // chi_square > chi_square_threshold
    double misfit = 0.0;                 // chi_square / effective_points (NaN when nothing is scored)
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
    // A fines-ratio sample is near-empty, and reported apart from the headline RMSE, below this
    // fraction of the curve's median mass share.
    double near_empty_fraction = 0.5;
    // Count the fines-ratio evidence by its effective number of independent samples (see the
    // error model above); off by default.
    bool count_correlated_samples = false;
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


// Whether a curve or a scalar counts in chi^2 (it has a spread to be judged against).
inline bool scored(const CurveComparison& c) { return std::isfinite(c.chi_square); }
inline bool scored(const ScalarComparison& s) { return s.present && std::isfinite(s.z); }

// n_eff / n = (1 - rho) / (1 + rho), rho clipped to [0, 0.9].
double evidence_fraction(double lag1_autocorrelation);

// The mass-weighted RMSE of c's residuals with the given share per point (c.x.size() of them),
// near-empty below near_empty_fraction x their median. Throws std::invalid_argument when the
// sizes differ.
MassWeightedError mass_weighted_error(const CurveComparison& c, const std::vector<double>& mass_share,
                                      double near_empty_fraction);

// The cases once each: repeated names (a study's replicates) count once, the first kept.
std::vector<SiloCase> unique_cases(const std::vector<SiloCase>& cases);
// The measured mixture of a binary case (by diameter ratio and fines fraction, within
// `tolerance`), nullptr when none or the case is no binary mixture. Throws DiagnosisError
// ("measured", naming the case) when several mixtures match.
const analysis::MeasuredCase* measured_mixture(const analysis::MeasuredDataset& measured, const SiloCase& c,
                                               double tolerance);
// The comparison's case of this name; nullptr when there is none (or no comparison).
const CaseComparison* find_case(const ModelComparison* comparison, const std::string& name);

}  // namespace granary::diagnosis
