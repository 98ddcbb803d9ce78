#pragma once
// Scores for the diagnosis step: how well a candidate model explains the measured curves given
// the replicate noise, penalised by how many parameters were fitted to get there.
#include <cstddef>
#include <span>

namespace granary::analysis {

// sum (r_i / sigma_i)^2; sigma_i > 0 (floor a zero replicate spread before calling).
double chi_square(std::span<const double> residuals, std::span<const double> sigma);

struct ModelScore {
    double chi_square = 0.0;
    std::size_t n_points = 0;
    std::size_t n_parameters = 0;
    double aic = 0.0;            // chi_square + 2 k: AIC for Gaussian errors of known sigma, up to a constant
};
ModelScore score_model(std::span<const double> residuals, std::span<const double> sigma,
                       std::size_t n_parameters);

// A candidate is a significant improvement when it lowers the score by more than 2. The
// parameter cost is already inside the score, so a fixed threshold is enough: for a nested
// candidate with 1, 2, 3 extra parameters, "delta > 2" means the chi-square drops by more than
// 4, 6, 8, close to the 95 % chi-square quantiles 3.84, 5.99, 7.81 of a likelihood-ratio test;
// it is also the usual "delta AIC > 2" rule of thumb for non-nested candidates.
inline constexpr double kSignificantScoreDrop = 2.0;

struct ScoreComparison {
    double improvement = 0.0;    // current.aic - candidate.aic; positive: the candidate is better
    bool significant = false;    // improvement > kSignificantScoreDrop
};
// Both scores must be over the same number of points (otherwise they are not comparable).
ScoreComparison compare_scores(const ModelScore& current, const ModelScore& candidate);

}  // namespace granary::analysis
