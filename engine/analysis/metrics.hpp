#pragma once
// Comparing a simulated curve with a measured one: interpolation, the thesis error measures
// (eq. 7.1-7.2) and a residual breakdown over the three regions of a phi_F/phi_F0 curve.
#include <cstddef>
#include <span>
#include <vector>

#include "analysis/curve.hpp"

namespace granary::analysis {

// Piecewise-linear y(at); clamped to the end values outside [x.front(), x.back()].
// The curve needs >= 1 point, finite values and strictly increasing x.
double interpolate(const Curve& curve, double at);
std::vector<double> interpolate(const Curve& curve, std::span<const double> at);

// simulated(x_i) - measured.y_i at every measured point.
std::vector<double> residuals(const Curve& simulated, const Curve& measured);

struct CurveError {
    double rmse = 0.0;       // sqrt(mean of residual^2)            (eq. 7.1)
    double nrmse = 0.0;      // rmse / mean of measured y            (eq. 7.2)
    std::size_t n_points = 0;
};
CurveError curve_error(const Curve& simulated, const Curve& measured);

// One region of M/M0. A measured point x belongs to it when x_low < x <= x_high (x is the
// cumulative ratio at the END of a trolley sample, so a sample ending at 0.2 is still early).
struct RegionResidual {
    double x_low = 0.0, x_high = 0.0;
    std::size_t n_points = 0;              // measured points in the region
    double mean_residual = 0.0;            // mean of simulated - measured; NaN when n_points = 0
    // The feature of the region on each curve: its maximum for the early excess and the final
    // rise, its minimum for the middle retention; taken over each curve's own points in the
    // region, NaN when a curve has none there.
    double simulated_extreme = 0.0, simulated_extreme_x = 0.0;
    double measured_extreme = 0.0, measured_extreme_x = 0.0;
    // Noise rule: with replicate spread sigma_i at the region's n points, the mean residual
    // has standard error rms(sigma)/sqrt(n); a |mean residual| beyond twice that (about 95 %
    // two-sided) is called significant, anything smaller may be replicate noise.
    double noise_threshold = 0.0;          // 2 * rms(sigma) / sqrt(n)
    bool significant = false;
};

struct RegionResiduals {
    RegionResidual early_excess;       // M/M0 <= early_end
    RegionResidual middle_retention;   // early_end < M/M0 <= final_start
    RegionResidual final_rise;         // M/M0 > final_start
};

// replicate_std: the replicate simulations' standard deviation at each measured point.
RegionResiduals residual_by_region(const Curve& simulated, const Curve& measured,
                                   std::span<const double> replicate_std, double early_end = 0.2,
                                   double final_start = 0.8);

}  // namespace granary::analysis
