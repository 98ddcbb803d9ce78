#include "analysis/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "analysis/data_error.hpp"
#include "analysis/fit.hpp"

namespace granary::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

void validate_curve(const Curve& curve, const std::string& name) {
    if (curve.x.empty()) throw DataError(name + ".x", "empty curve");
    require_same_size(curve.y.size(), curve.x.size(), name + ".y");
    require_finite(curve.x, name + ".x");
    require_finite(curve.y, name + ".y");
    require_strictly_increasing(curve.x, name + ".x");
}

double interpolate_validated(const Curve& c, double at) {
    if (at <= c.x.front()) return c.y.front();
    if (at >= c.x.back()) return c.y.back();
    const std::size_t hi = std::upper_bound(c.x.begin(), c.x.end(), at) - c.x.begin();
    const std::size_t lo = hi - 1;
    const double w = (at - c.x[lo]) / (c.x[hi] - c.x[lo]);
    return c.y[lo] + w * (c.y[hi] - c.y[lo]);
}

bool in_region(double x, double low, double high) { return x > low && x <= high; }

// Extreme of y over the curve's points in the region; better(a, b) says a beats b.
void find_extreme(const Curve& c, double low, double high, const std::function<bool(double, double)>& better,
                  double& value, double& at) {
    value = at = kNaN;
    for (std::size_t i = 0; i < c.x.size(); ++i) {
        if (!in_region(c.x[i], low, high)) continue;
        if (std::isnan(value) || better(c.y[i], value)) {
            value = c.y[i];
            at = c.x[i];
        }
    }
}

RegionResidual summarise_region(const Curve& simulated, const Curve& measured,
                                const std::vector<double>& r, std::span<const double> sigma, double low,
                                double high, const std::function<bool(double, double)>& better) {
    RegionResidual region;
    region.x_low = low;
    region.x_high = high;
    double sum = 0.0, sum_sigma2 = 0.0;
    for (std::size_t i = 0; i < measured.x.size(); ++i) {
        if (!in_region(measured.x[i], low, high)) continue;
        ++region.n_points;
        sum += r[i];
        sum_sigma2 += sigma[i] * sigma[i];
    }
    find_extreme(simulated, low, high, better, region.simulated_extreme, region.simulated_extreme_x);
    find_extreme(measured, low, high, better, region.measured_extreme, region.measured_extreme_x);
    if (region.n_points == 0) {
        region.mean_residual = region.noise_threshold = kNaN;
        return region;
    }
    const double n = static_cast<double>(region.n_points);
    region.mean_residual = sum / n;
    region.noise_threshold = 2.0 * std::sqrt(sum_sigma2 / n) / std::sqrt(n);
    region.significant = std::abs(region.mean_residual) > region.noise_threshold;
    return region;
}

}  // namespace

double interpolate(const Curve& curve, double at) {
    validate_curve(curve, "curve");
    require_finite(at, "at");
    return interpolate_validated(curve, at);
}

std::vector<double> interpolate(const Curve& curve, std::span<const double> at) {
    validate_curve(curve, "curve");
    require_finite(at, "at");
    std::vector<double> values;
    values.reserve(at.size());
    for (double a : at) values.push_back(interpolate_validated(curve, a));
    return values;
}

std::vector<double> residuals(const Curve& simulated, const Curve& measured) {
    validate_curve(simulated, "simulated");
    validate_curve(measured, "measured");
    std::vector<double> r = interpolate(simulated, measured.x);
    for (std::size_t i = 0; i < r.size(); ++i) r[i] -= measured.y[i];
    return r;
}

CurveError curve_error(const Curve& simulated, const Curve& measured) {
    const std::vector<double> r = residuals(simulated, measured);
    const double measured_mean = mean(measured.y);
    if (measured_mean == 0.0) throw DataError("measured.y", "mean is zero; NRMSE is undefined");
    double sum_sq = 0.0;
    for (double v : r) sum_sq += v * v;
    CurveError error;
    error.n_points = r.size();
    error.rmse = std::sqrt(sum_sq / static_cast<double>(r.size()));
    error.nrmse = error.rmse / measured_mean;
    return error;
}

RegionResiduals residual_by_region(const Curve& simulated, const Curve& measured,
                                   std::span<const double> replicate_std, double early_end,
                                   double final_start) {
    const std::vector<double> r = residuals(simulated, measured);
    require_same_size(replicate_std.size(), measured.x.size(), "replicate_std");
    require_finite(replicate_std, "replicate_std");
    for (double s : replicate_std)
        if (s < 0.0) throw DataError("replicate_std", "must not be negative");
    if (!(early_end < final_start)) throw DataError("early_end", "must be below final_start");

    const auto larger = [](double a, double b) { return a > b; };
    const auto smaller = [](double a, double b) { return a < b; };
    return {summarise_region(simulated, measured, r, replicate_std, -kInf, early_end, larger),
            summarise_region(simulated, measured, r, replicate_std, early_end, final_start, smaller),
            summarise_region(simulated, measured, r, replicate_std, final_start, kInf, larger)};
}

}  // namespace granary::analysis
