#include "analysis/fit.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include "analysis/data_error.hpp"

namespace granary::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double mean(std::span<const double> values) {
    if (values.empty()) throw DataError("values", "empty");
    double sum = 0.0;
    for (double v : values) sum += v;
    return sum / static_cast<double>(values.size());
}

LineFit fit_line(std::span<const double> x, std::span<const double> y) {
    require_same_size(y.size(), x.size(), "y");
    if (x.size() < 2) throw DataError("x", "need at least 2 points for a line");
    require_finite(x, "x");
    require_finite(y, "y");

    // Centred sums: no cancellation when x is large compared with its spread (absolute times).
    const double x_mean = mean(x), y_mean = mean(y);
    double sxx = 0.0, sxy = 0.0, syy = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double dx = x[i] - x_mean, dy = y[i] - y_mean;
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if (sxx == 0.0) throw DataError("x", "all x are equal; the slope is undefined");

    LineFit fit;
    fit.slope = sxy / sxx;
    fit.intercept = y_mean - fit.slope * x_mean;
    double ss_residual = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double r = y[i] - (fit.intercept + fit.slope * x[i]);
        ss_residual += r * r;
    }
    fit.r_squared = syy > 0.0 ? 1.0 - ss_residual / syy : 1.0;
    const double dof = static_cast<double>(x.size()) - 2.0;
    fit.slope_std_error = dof > 0.0 ? std::sqrt(ss_residual / dof / sxx) : kNaN;
    return fit;
}

FlowRateFit fit_flow_rate(std::span<const double> times_s, std::span<const double> cumulative_mass_kg,
                          double low_fraction, double high_fraction) {
    require_same_size(cumulative_mass_kg.size(), times_s.size(), "cumulative_mass_kg");
    require_finite(times_s, "times_s");
    require_finite(cumulative_mass_kg, "cumulative_mass_kg");
    require_strictly_increasing(times_s, "times_s");
    if (!(0.0 <= low_fraction && low_fraction < high_fraction && high_fraction <= 1.0))
        throw DataError("low_fraction", "need 0 <= low_fraction < high_fraction <= 1");

    FlowRateFit result;
    if (cumulative_mass_kg.empty() || !(cumulative_mass_kg.back() > 0.0)) return result;

    const double low = low_fraction * cumulative_mass_kg.back();
    const double high = high_fraction * cumulative_mass_kg.back();
    std::vector<double> t, m;
    for (std::size_t i = 0; i < times_s.size(); ++i) {
        if (cumulative_mass_kg[i] < low || cumulative_mass_kg[i] > high) continue;
        t.push_back(times_s[i]);
        m.push_back(cumulative_mass_kg[i]);
    }
    result.n_points = t.size();
    if (t.empty()) return result;
    result.t_start_s = t.front();
    result.t_end_s = t.back();
    if (t.size() < 3) return result;
    result.line = fit_line(t, m);
    result.valid = true;
    return result;
}

ReplicateStats replicate_stats(std::span<const double> values) {
    require_finite(values, "values");
    ReplicateStats stats;
    stats.n = values.size();
    stats.mean = mean(values);
    if (stats.n < 2) {
        stats.variance = stats.std_dev = stats.std_error = kNaN;
        return stats;
    }
    double ss = 0.0;
    for (double v : values) ss += (v - stats.mean) * (v - stats.mean);
    stats.variance = ss / static_cast<double>(stats.n - 1);
    stats.std_dev = std::sqrt(stats.variance);
    stats.std_error = stats.std_dev / std::sqrt(static_cast<double>(stats.n));
    return stats;
}

}  // namespace granary::analysis
