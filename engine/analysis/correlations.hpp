#pragma once
// Closed-form references the simulations are checked against (thesis §2.2, §3.2.3).
#include <span>

namespace granary::analysis {

struct BeverlooConstants {
    double C = 0.58;               // 0.64 for glass beads
    double k = 1.5;                // empty-annulus width in grain diameters; spheres
    double g = 9.81;               // m/s^2
    double hopper_factor = 1.0;    // multiply in hopper_factor(alpha) to apply it; off by default
};

// Beverloo mass flow rate W = C rho_b sqrt(g) (B - k d)^2.5 [kg/s].
// Throws DataError unless all inputs are positive and B > k d.
double beverloo_flow_rate(double bulk_density_kg_m3, double outlet_diameter_m, double particle_diameter_m,
                          const BeverlooConstants& constants = {});

// (tan alpha)^-0.35 for a hopper half-angle alpha (from the vertical) below 45 deg, else 1.
double hopper_factor(double half_angle_rad);

// The d to put into Beverloo for a mixture: sum(w_i d_i) / sum(w_i) with w_i the mass fractions
// (need not sum to 1). A mixture rule is a modelling choice; the mass-weighted mean is the
// simplest and weights each species by how much of the outflowing stream it makes up.
double mass_weighted_mean_diameter(std::span<const double> diameters_m, std::span<const double> mass_fractions);

// Arteaga & Tuzun: fines mass fraction above which discharge segregation vanishes, 4/(4 + DR).
double arteaga_tuzun_limit(double diameter_ratio);

}  // namespace granary::analysis
