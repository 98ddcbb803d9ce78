#include "dem/material.hpp"

#include <cmath>
#include <numbers>

namespace granary::dem {

namespace {
void require(bool ok, const std::string& what) {
    if (!ok) throw MaterialError(what);
}
}  // namespace

int MaterialTable::add_type(const std::string& name, const Material& m) {
    // LIGGGHTS refuses these ranges; so do we, naming the value.
    const double y = m.youngs_modulus_pa;
    require(((y >= 5e6 || (soft_particles_ && y > 0.0)) && (y <= 1e9 || hard_particles_)) || y >= 1e19,
            name + ".youngs_modulus_pa = " + std::to_string(y) +
                " is outside [5e6, 1e9] Pa (>= 1e19 stands for a rigid wall; "
                "set_hard_particles/set_soft_particles lift the bounds)");
    require(m.poisson_ratio >= 0.0 && m.poisson_ratio <= 0.5,
            name + ".poisson_ratio = " + std::to_string(m.poisson_ratio) + " is outside [0, 0.5]");
    require(m.density_kg_m3 > 0.0, name + ".density_kg_m3 must be > 0");
    materials_.push_back(m);
    names_.push_back(name);
    grow();
    return type_count() - 1;
}

void MaterialTable::grow() {
    const int n = type_count();
    std::vector<PairConstants> c(n * n);
    std::vector<char> d(n * n, 0);
    for (int a = 0; a < n - 1; ++a)
        for (int b = 0; b < n - 1; ++b) {
            c[a * n + b] = constants_[a * (n - 1) + b];
            d[a * n + b] = defined_[a * (n - 1) + b];
        }
    constants_.swap(c);
    defined_.swap(d);
}

void MaterialTable::set_pair(int a, int b, const PairCoefficients& k) {
    const std::string pair_name = name(a) + "-" + name(b);
    require(k.restitution > 0.05 && k.restitution <= 1.0,
            pair_name + ".restitution = " + std::to_string(k.restitution) + " is outside (0.05, 1]");
    require(k.sliding_friction >= 0.0, pair_name + ".sliding_friction must be >= 0");
    require(k.rolling_friction >= 0.0, pair_name + ".rolling_friction must be >= 0");
    const Material& i = material(a);
    const Material& j = material(b);
    PairConstants p;
    p.youngs_eff = 1.0 / ((1 - i.poisson_ratio * i.poisson_ratio) / i.youngs_modulus_pa +
                          (1 - j.poisson_ratio * j.poisson_ratio) / j.youngs_modulus_pa);
    p.shear_eff = 1.0 / (2 * (2 - i.poisson_ratio) * (1 + i.poisson_ratio) / i.youngs_modulus_pa +
                         2 * (2 - j.poisson_ratio) * (1 + j.poisson_ratio) / j.youngs_modulus_pa);
    const double log_e = std::log(k.restitution);
    p.beta = log_e / std::sqrt(log_e * log_e + std::numbers::pi * std::numbers::pi);
    p.sliding_friction = k.sliding_friction;
    p.rolling_friction = k.rolling_friction;
    const int n = type_count();
    constants_[a * n + b] = constants_[b * n + a] = p;
    defined_[a * n + b] = defined_[b * n + a] = 1;
}

double rayleigh_time(double radius_m, const Material& m) {
    const double shear_modulus = m.youngs_modulus_pa / (2 * (1 + m.poisson_ratio));
    return std::numbers::pi * radius_m * std::sqrt(m.density_kg_m3 / shear_modulus) /
           (0.1631 * m.poisson_ratio + 0.8766);
}

}  // namespace granary::dem
