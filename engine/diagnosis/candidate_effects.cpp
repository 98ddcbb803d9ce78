#include "diagnosis/candidate_effects.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "silo/grain_shape.hpp"

namespace granary::diagnosis {

using namespace silo;

namespace {

constexpr double kSame = 1e-12;

double largest_grain_diameter(const SiloCase& c) {
    double d = 0.0;
    for (const SpeciesSpec& s : c.species) d = std::max(d, largest_diameter(s));
    return d;
}

// ---- particle_shape ----
// Rows of three spheres: aspect ratio 1 is the sphere (the three coincide), so the spherical
// baseline is a member of the family, and the grains lengthen smoothly up to three spheres in a row.
constexpr int kShapeSpheres = 3;

std::optional<std::vector<double>> particle_shape_baseline(const SiloCase& c) {
    std::vector<double> ar{1.0, 1.0};
    for (std::size_t k = 0; k < c.species.size() && k < 2; ++k) {
        const SpeciesSpec& s = c.species[k];
        if (s.aspect_ratio > 1.0 && s.clump_spheres != kShapeSpheres) return std::nullopt;   // other rows
        ar[k] = s.aspect_ratio;
    }
    return ar;
}

SiloCase particle_shape_apply(const SiloCase& base, const std::vector<double>& p) {
    SiloCase c = base;
    for (std::size_t k = 0; k < c.species.size() && k < 2; ++k) {
        c.species[k].aspect_ratio = p[k];
        if (p[k] > 1.0) c.species[k].clump_spheres = kShapeSpheres;   // (unused by spheres)
    }
    return c;
}

// ---- size_spread ----
std::optional<std::vector<double>> size_spread_baseline(const SiloCase& c) {
    std::optional<double> w;
    for (const SpeciesSpec& s : c.species) {
        double here = 0.0;
        if (s.distribution == SizeDistribution::uniform_volume) return std::nullopt;
        if (s.distribution == SizeDistribution::uniform_diameter) {
            if (std::abs(0.5 * (s.diameter_min_m + s.diameter_max_m) - s.diameter_m) > 1e-9 * s.diameter_m)
                return std::nullopt;   // a cut not centred on the nominal diameter
            here = (s.diameter_max_m - s.diameter_min_m) / (s.diameter_max_m + s.diameter_min_m);
        }
        if (w && std::abs(*w - here) > 1e-9) return std::nullopt;   // species spread differently
        w = here;
    }
    return std::vector<double>{w.value_or(0.0)};
}

SiloCase size_spread_apply(const SiloCase& base, const std::vector<double>& p) {
    SiloCase c = base;
    const double w = p[0];
    for (SpeciesSpec& s : c.species) {
        if (w <= 0.0) {
            s.distribution = SizeDistribution::single;
            s.diameter_min_m = s.diameter_max_m = 0.0;
        } else {
            s.distribution = SizeDistribution::uniform_diameter;
            s.diameter_min_m = s.diameter_m * (1.0 - w);
            s.diameter_max_m = s.diameter_m * (1.0 + w);
        }
    }
    return c;
}

// ---- lab_filling ----
std::optional<std::vector<double>> lab_filling_baseline(const SiloCase& c) {
    if (c.filling.protocol != FillingProtocol::batches) return std::nullopt;
    return std::vector<double>{c.filling.region_radius_m / (0.5 * c.geometry.bin_diameter_m)};
}

SiloCase lab_filling_apply(const SiloCase& base, const std::vector<double>& p) {
    SiloCase c = base;
    c.filling.protocol = FillingProtocol::batches;
    // The pour region must hold a coarse particle with room to spare.
    c.filling.region_radius_m = std::max(p[0] * 0.5 * c.geometry.bin_diameter_m, 0.75 * largest_grain_diameter(c));
    if (c.filling.batch_count < 1) c.filling.batch_count = 1;
    // Each batch may take up to run.max_settle_time_s to come to rest: a fill time limit sized
    // for one stream would fail the run (thesis rig, 10 batches: 3 s is too short).
    c.run.max_fill_time_s = std::max(c.run.max_fill_time_s,
                                     base.run.max_fill_time_s + c.filling.batch_count * c.run.max_settle_time_s);
    return c;
}

// ---- hopper_roughness ----
std::optional<std::vector<double>> hopper_baseline(const SiloCase& c) {
    if (c.species.size() > 1 &&
        std::abs(c.contact.coarse_hopper.sliding_friction - c.contact.fines_hopper.sliding_friction) > kSame)
        return std::nullopt;
    return std::vector<double>{c.contact.coarse_hopper.sliding_friction, 1.0};
}

SiloCase hopper_apply(const SiloCase& base, const std::vector<double>& p) {
    SiloCase c = base;
    c.contact.coarse_hopper.sliding_friction = c.contact.fines_hopper.sliding_friction = p[0];
    c.contact.coarse_hopper.rolling_friction *= p[1];
    c.contact.fines_hopper.rolling_friction *= p[1];
    return c;
}

// ---- pair_rolling ----
std::optional<std::vector<double>> pair_rolling_baseline(const SiloCase& c) {
    return std::vector<double>{c.contact.coarse_fines.rolling_friction};
}

SiloCase pair_rolling_apply(const SiloCase& base, const std::vector<double>& p) {
    SiloCase c = base;
    c.contact.coarse_fines.rolling_friction = p[0];
    return c;
}

std::vector<CandidateEffect> make_registry() {
    std::vector<CandidateEffect> r;
    {
        CandidateEffect e;
        e.name = "particle_shape";
        e.title = "particle shape";
        e.description = "Elongated grains as rigid rows of three overlapping spheres (the volume of the sphere of the "
                        "species' diameter) instead of spheres: the cause the thesis names (§7), as the voids between "
                        "coarse grains and the way fines pass them depend on shape.";
        e.parameters = {{"coarse_aspect_ratio", "", "length / width of the coarse grains (1: spheres)", 1.0, 3.0},
                        {"fines_aspect_ratio", "", "length / width of the fines (1: spheres)", 1.0, 3.0}};
        e.baseline_values_fn = particle_shape_baseline;
        e.apply_fn = particle_shape_apply;
        r.push_back(std::move(e));
    }
    {
        CandidateEffect e;
        e.name = "size_spread";
        e.title = "size spread within sieve cuts";
        e.description = "Each species drawn uniformly in diameter from its sieve cut d (1 - w) .. d (1 + w) "
                        "instead of one size d.";
        e.parameters = {{"relative_half_width", "", "w: half-width of the cut / nominal diameter", 0.0, 0.2}};
        e.baseline_values_fn = size_spread_baseline;
        e.apply_fn = size_spread_apply;
        r.push_back(std::move(e));
    }
    {
        CandidateEffect e;
        e.name = "lab_filling";
        e.title = "lab filling through a narrow pour";
        e.description = "The fill poured through a narrow region on the axis, in filling.batch_count batches one after "
                        "another, each let come to rest (the lab lowered 100 g batches by hand); the heap it builds "
                        "sorts the grains before the discharge starts.";
        e.parameters = {{"pour_radius_fraction", "", "pour-region radius / bin radius", 0.1, 0.9}};
        e.baseline_values_fn = lab_filling_baseline;
        e.apply_fn = lab_filling_apply;
        r.push_back(std::move(e));
    }
    {
        CandidateEffect e;
        e.name = "hopper_roughness";
        e.title = "hopper wall roughness";
        e.description = "Hopper wall friction separate from the bin's (the lab hopper is lined with P400 sandpaper).";
        e.parameters = {{"hopper_sliding_friction", "", "sliding friction of both species on the hopper", 0.2, 1.0},
                        {"hopper_rolling_factor", "", "factor on the hopper rolling-friction coefficients", 0.5, 2.5}};
        e.baseline_values_fn = hopper_baseline;
        e.apply_fn = hopper_apply;
        r.push_back(std::move(e));
    }
    {
        CandidateEffect e;
        e.name = "pair_rolling";
        e.title = "fines-coarse rolling resistance";
        e.description = "A rolling-friction coefficient of the fines-coarse pair of its own.";
        e.parameters = {{"coarse_fines_rolling_friction", "", "rolling friction of fines-coarse contacts", 0.1, 1.5}};
        e.baseline_values_fn = pair_rolling_baseline;
        e.apply_fn = pair_rolling_apply;
        r.push_back(std::move(e));
    }
    return r;
}

}  // namespace

std::optional<std::vector<double>> CandidateEffect::baseline_values(const SiloCase& base) const {
    if (!available || !baseline_values_fn) throw std::logic_error("candidate " + name + " is not available");
    return baseline_values_fn(base);
}

SiloCase CandidateEffect::apply(const SiloCase& base, const std::vector<double>& params) const {
    if (!available || !apply_fn) throw std::logic_error("candidate " + name + " is not available");
    if (params.size() != parameters.size())
        throw std::invalid_argument(name + ": " + std::to_string(parameters.size()) + " parameters expected, got " +
                                    std::to_string(params.size()));
    for (std::size_t i = 0; i < params.size(); ++i) {
        const ParameterSpec& p = parameters[i];
        if (!std::isfinite(params[i]) || params[i] < p.min - kSame || params[i] > p.max + kSame)
            throw std::invalid_argument(name + "." + p.name + " = " + std::to_string(params[i]) + " is outside [" +
                                        std::to_string(p.min) + ", " + std::to_string(p.max) + "]");
    }
    return apply_fn(base, params);
}

const std::vector<CandidateEffect>& default_candidates() {
    static const std::vector<CandidateEffect> registry = make_registry();
    return registry;
}

const CandidateEffect* find_candidate(std::string_view name, const std::vector<CandidateEffect>& candidates) {
    for (const CandidateEffect& c : candidates)
        if (c.name == name) return &c;
    return nullptr;
}

CandidateEffect combined_effect(const CandidateEffect& a, const CandidateEffect& b) {
    if (a.name == b.name) throw std::invalid_argument("combined_effect: " + a.name + " with itself");
    CandidateEffect c;
    c.name = a.name + "+" + b.name;
    c.title = a.title + " and " + b.title;
    c.description = a.description + " Together with: " + b.description;
    c.parameters = a.parameters;
    c.parameters.insert(c.parameters.end(), b.parameters.begin(), b.parameters.end());
    c.available = a.available && b.available;
    c.unavailable_reason = !a.available ? a.unavailable_reason : b.unavailable_reason;
    const std::size_t na = a.parameters.size();
    c.baseline_values_fn = [a, b](const SiloCase& base) -> std::optional<std::vector<double>> {
        std::optional<std::vector<double>> va = a.baseline_values(base), vb = b.baseline_values(base);
        if (!va || !vb) return std::nullopt;
        va->insert(va->end(), vb->begin(), vb->end());
        return va;
    };
    c.apply_fn = [a, b, na](const SiloCase& base, const std::vector<double>& p) {
        const std::vector<double> pa(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(na)), pb(p.begin() + static_cast<std::ptrdiff_t>(na), p.end());
        return b.apply(a.apply(base, pa), pb);
    };
    return c;
}

std::optional<CandidateEffect> resolve_candidate(std::string_view name, const std::vector<CandidateEffect>& candidates) {
    const std::size_t plus = name.find('+');
    if (plus == std::string_view::npos) {
        const CandidateEffect* e = find_candidate(name, candidates);
        return e ? std::optional<CandidateEffect>(*e) : std::nullopt;
    }
    const CandidateEffect* a = find_candidate(name.substr(0, plus), candidates);
    const CandidateEffect* b = find_candidate(name.substr(plus + 1), candidates);
    if (!a || !b || a == b) return std::nullopt;
    return combined_effect(*a, *b);
}

std::vector<double> probe_values(const ParameterSpec& p, double current, bool has_current, int count) {
    if (count < 1) throw std::invalid_argument("probe count must be >= 1");
    const double lo = p.min, hi = p.max, span = hi - lo;
    std::vector<double> v;
    if (!has_current || current < lo || current > hi) {
        for (int k = 0; k < count; ++k) v.push_back(lo + span * (k + 0.5) / count);
        return v;
    }
    const double below = current - lo, above = hi - current;
    int n_below = 0, n_above = 0;
    if (below <= 0.25 * span) {
        n_above = count;
    } else if (above <= 0.25 * span) {
        n_below = count;
    } else if (count == 1) {
        (above >= below ? n_above : n_below) = 1;
    } else {
        n_below = std::clamp(static_cast<int>(std::lround(count * below / span)), 1, count - 1);
        n_above = count - n_below;
    }
    for (int k = n_below; k >= 1; --k) v.push_back(current - below * k / n_below);
    for (int k = 1; k <= n_above; ++k) v.push_back(current + above * k / n_above);
    return v;
}

}  // namespace granary::diagnosis
