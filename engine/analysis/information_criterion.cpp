#include "analysis/information_criterion.hpp"

#include <cmath>
#include <string>

#include "analysis/data_error.hpp"

namespace granary::analysis {

double chi_square(std::span<const double> residuals, std::span<const double> sigma) {
    require_same_size(sigma.size(), residuals.size(), "sigma");
    require_finite(residuals, "residuals");
    double sum = 0.0;
    for (std::size_t i = 0; i < residuals.size(); ++i) {
        if (!(sigma[i] > 0.0) || !std::isfinite(sigma[i]))
            throw DataError("sigma[" + std::to_string(i) + "]", "must be a positive finite number");
        const double z = residuals[i] / sigma[i];
        sum += z * z;
    }
    return sum;
}

ModelScore score_model(std::span<const double> residuals, std::span<const double> sigma,
                       std::size_t n_parameters) {
    if (residuals.empty()) throw DataError("residuals", "empty");
    ModelScore score;
    score.chi_square = chi_square(residuals, sigma);
    score.n_points = residuals.size();
    score.n_parameters = n_parameters;
    score.aic = score.chi_square + 2.0 * static_cast<double>(n_parameters);
    return score;
}

ScoreComparison compare_scores(const ModelScore& current, const ModelScore& candidate) {
    if (current.n_points != candidate.n_points)
        throw DataError("candidate.n_points", "scores over different numbers of points are not comparable");
    ScoreComparison comparison;
    comparison.improvement = current.aic - candidate.aic;
    comparison.significant = comparison.improvement > kSignificantScoreDrop;
    return comparison;
}

}  // namespace granary::analysis
