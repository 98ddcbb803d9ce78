#pragma once
// The scored points of one model, laid over a reference's point set (the baseline's): what the
// held-out score, the fit's training score and the comparison of two candidates are made of.
// Every model is scored on the same points, with the spread of the reference.
#include <cstddef>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "analysis/estimated_spread.hpp"
#include "diagnosis/comparison.hpp"

namespace granary::diagnosis {

struct ScoredPoints {
    std::vector<double> residual, sigma, measured_noise, dof;
    // A point's share of the evidence: its curve's evidence_fraction for a fines-ratio point
    // (comparison.hpp), 1 for a scalar; it multiplies the point's chi^2 term and its variance.
    std::vector<double> weight;
    std::vector<char> capped;      // fines-ratio points (robust), not scalars
    double robust_k = 0.0;
    bool complete = true;          // false: the model lacks a point the reference scores
    double term(std::size_t i) const {
        const double z = residual[i] / sigma[i];
        return weight[i] * (capped[i] ? analysis::robust_square(z, robust_k) : z * z);
    }
    // The mean of chi_square() for a model right within noise: the sum of the weights.
    double effective_points() const {
        double s = 0.0;
        for (double w : weight) s += w;
        return s;
    }
    double chi_square() const {
        if (!complete) return std::numeric_limits<double>::infinity();
        double s = 0.0;
        for (std::size_t i = 0; i < residual.size(); ++i) s += term(i);
        return s;
    }
};

// The points `reference` scores on `cases`, with the model's residual and sigma at each; a
// point the model lacks (a failed run) makes the set incomplete (chi^2 = inf).
ScoredPoints scored_points(const ModelComparison& model, const ModelComparison& reference,
                           const std::set<std::string>& cases, double robust_k);

// The chi-square difference a.chi - b.chi, and its standard deviation if both models were
// equally good: per point, r_a^2/s_a^2 and r_b^2/s_b^2 are chi^2_1 variables whose noises share
// the measurement's, correlation rho = m^2 / (s_a s_b), so the difference has variance
// 4 (1 - rho^2), times the point's weight.
struct Difference {
    double delta = 0.0, noise = 0.0;
};
Difference chi_square_difference(const ScoredPoints& a, const ScoredPoints& b);

}  // namespace granary::diagnosis
