#include "analysis/correlations.hpp"

#include <cmath>
#include <numbers>

#include "analysis/data_error.hpp"

namespace granary::analysis {

namespace {
void require_positive(double value, const std::string& field) {
    if (!(value > 0.0) || !std::isfinite(value)) throw DataError(field, "must be a positive finite number");
}
}  // namespace

double beverloo_flow_rate(double bulk_density_kg_m3, double outlet_diameter_m, double particle_diameter_m,
                          const BeverlooConstants& constants) {
    require_positive(bulk_density_kg_m3, "bulk_density_kg_m3");
    require_positive(outlet_diameter_m, "outlet_diameter_m");
    require_positive(particle_diameter_m, "particle_diameter_m");
    require_positive(constants.C, "C");
    require_positive(constants.g, "g");
    require_positive(constants.hopper_factor, "hopper_factor");
    require_finite(constants.k, "k");
    const double effective_outlet = outlet_diameter_m - constants.k * particle_diameter_m;
    if (!(effective_outlet > 0.0))
        throw DataError("outlet_diameter_m", "must exceed k * particle diameter");
    return constants.hopper_factor * constants.C * bulk_density_kg_m3 * std::sqrt(constants.g) *
           std::pow(effective_outlet, 2.5);
}

double hopper_factor(double half_angle_rad) {
    if (!(half_angle_rad > 0.0 && half_angle_rad < std::numbers::pi / 2))
        throw DataError("half_angle_rad", "must be between 0 and pi/2");
    return half_angle_rad < std::numbers::pi / 4 ? std::pow(std::tan(half_angle_rad), -0.35) : 1.0;
}

double mass_weighted_mean_diameter(std::span<const double> diameters_m, std::span<const double> mass_fractions) {
    require_same_size(mass_fractions.size(), diameters_m.size(), "mass_fractions");
    double weighted = 0.0, total = 0.0;
    for (std::size_t i = 0; i < diameters_m.size(); ++i) {
        require_positive(diameters_m[i], "diameters_m[" + std::to_string(i) + "]");
        require_finite(mass_fractions[i], "mass_fractions[" + std::to_string(i) + "]");
        if (mass_fractions[i] < 0.0)
            throw DataError("mass_fractions[" + std::to_string(i) + "]", "must not be negative");
        weighted += mass_fractions[i] * diameters_m[i];
        total += mass_fractions[i];
    }
    if (!(total > 0.0)) throw DataError("mass_fractions", "must have a positive sum");
    return weighted / total;
}

double arteaga_tuzun_limit(double diameter_ratio) {
    if (!(diameter_ratio >= 1.0) || !std::isfinite(diameter_ratio))
        throw DataError("diameter_ratio", "must be a finite number >= 1");
    return 4.0 / (4.0 + diameter_ratio);
}

}  // namespace granary::analysis
