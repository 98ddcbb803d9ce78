#pragma once
// Straight-line least squares, the flow-rate fit the lab uses (thesis Figure 3.3), and
// replicate statistics.
#include <cstddef>
#include <span>

namespace granary::analysis {

struct LineFit {                       // y = intercept + slope * x
    double intercept = 0.0;
    double slope = 0.0;
    double slope_std_error = 0.0;      // NaN for 2 points (no residual degrees of freedom)
    double r_squared = 0.0;            // 1 when all y are equal (the line fits them exactly)
};

// Needs >= 2 points, finite values, and x not all equal.
LineFit fit_line(std::span<const double> x, std::span<const double> y);

struct FlowRateFit {
    LineFit line;                      // slope = mass flow rate [kg/s], intercept [kg]
    double t_start_s = 0.0;            // first and last time inside the fitted window
    double t_end_s = 0.0;
    std::size_t n_points = 0;          // points inside the window
    bool valid = false;                // false: fewer than 3 points, or nothing discharged
};

// Fits cumulative discharged mass vs time over the points whose mass lies in
// [low_fraction, high_fraction] x final mass, which leaves out the start-up transient and the
// emptying tail. Times must be strictly increasing.
FlowRateFit fit_flow_rate(std::span<const double> times_s, std::span<const double> cumulative_mass_kg,
                          double low_fraction = 0.2, double high_fraction = 0.8);

struct ReplicateStats {
    std::size_t n = 0;
    double mean = 0.0;
    double variance = 0.0;             // sample (n - 1) variance; NaN for one value
    double std_dev = 0.0;              // sqrt(variance)
    double std_error = 0.0;            // std_dev / sqrt(n)
};

double mean(std::span<const double> values);   // throws on empty
ReplicateStats replicate_stats(std::span<const double> values);

}  // namespace granary::analysis
