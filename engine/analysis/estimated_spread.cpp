#include "analysis/estimated_spread.hpp"

#include <algorithm>
#include <cmath>

namespace granary::analysis {

double chi_square_quantile(double n, double z) {
    if (n <= 0) return 0.0;
    const double a = 2.0 / (9.0 * n);
    const double c = 1.0 - a + z * std::sqrt(a);
    return n * c * c * c;
}

double scaled_chi_square_quantile(double n, double variance, double z) {
    if (n <= 0) return 0.0;
    if (!(variance > 0)) return chi_square_quantile(n, z);
    const double a = variance / (2.0 * n), b = 2.0 * n * n / variance;
    return a * chi_square_quantile(b, z);
}

double robust_square(double z, double k) { return k > 0 ? std::min(z * z, k * k) : z * z; }

double combined_dof(double own, double pooled) {
    if (!(own > 0)) return pooled;
    if (!(pooled > 0)) return own;
    return 4.0 / (1.0 / own + 1.0 / pooled);
}

double spread_mean_inflation(double nu) {
    nu = std::isfinite(nu) ? std::max(nu, 3.0) : 1e9;
    return nu / (nu - 2.0);
}

double spread_variance_factor(double nu) {
    nu = std::isfinite(nu) ? std::max(nu, 5.0) : 1e9;
    return (nu - 1.0) / (nu - 4.0);
}

double spread_difference_factor(double nu) {
    nu = std::isfinite(nu) ? std::max(nu, 5.0) : 1e9;
    return (nu - 2.0) / (nu - 4.0);
}

}  // namespace granary::analysis
