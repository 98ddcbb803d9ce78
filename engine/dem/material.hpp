#pragma once
// Materials (one per particle or wall type) and the per-type-pair contact coefficients,
// reduced once to the effective constants the force kernel needs.
#include <stdexcept>
#include <string>
#include <vector>

namespace granary::dem {

struct Material {
    double youngs_modulus_pa = 2.5e7;
    double poisson_ratio = 0.25;
    double density_kg_m3 = 1348.0;
};

struct PairCoefficients {
    double restitution = 0.5;
    double sliding_friction = 0.4;
    double rolling_friction = 0.0;
};

// Effective constants of a type pair (contact-model.md, "Effective properties").
struct PairConstants {
    double youngs_eff = 0.0;   // Y*
    double shear_eff = 0.0;    // G*
    double beta = 0.0;         // ln e / sqrt(ln^2 e + pi^2), <= 0
    double sliding_friction = 0.0;
    double rolling_friction = 0.0;
};

class MaterialError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

class MaterialTable {
public:
    // Returns the type index. Throws MaterialError naming the value out of LIGGGHTS's range.
    int add_type(const std::string& name, const Material& m);
    // LIGGGHTS's overrides of its Young's modulus range (commands `hard_particles yes` and
    // `soft_particles yes`): lift the upper (1e9 Pa) or the lower (5e6 Pa) bound for the types
    // added afterwards. Needed for benchmark materials such as glass (4.8e10 Pa).
    void set_hard_particles(bool allow) { hard_particles_ = allow; }
    void set_soft_particles(bool allow) { soft_particles_ = allow; }
    void set_pair(int a, int b, const PairCoefficients& c);  // symmetric

    int type_count() const { return static_cast<int>(materials_.size()); }
    const Material& material(int type) const { return materials_.at(type); }
    const std::string& name(int type) const { return names_.at(type); }
    const PairConstants& pair(int a, int b) const { return constants_[a * type_count() + b]; }
    bool has_pair(int a, int b) const { return defined_[a * type_count() + b]; }

private:
    void grow();
    std::vector<Material> materials_;
    std::vector<std::string> names_;
    std::vector<PairConstants> constants_;  // type_count^2, row-major
    std::vector<char> defined_;
    bool hard_particles_ = false;
    bool soft_particles_ = false;
};

double rayleigh_time(double radius_m, const Material& m);  // pi R sqrt(rho/G)/(0.1631 nu + 0.8766)

}  // namespace granary::dem
