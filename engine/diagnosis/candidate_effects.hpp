#pragma once
// Candidate causes of a model-vs-lab discrepancy, each a real extension of the silo model with
// one or two parameters of physical range. The diagnosis (diagnosis.hpp) fits each candidate's
// parameters to measured data and ranks them by held-out improvement.
//
// Registry (default_candidates(), in this order):
//   particle_shape        grains as rigid rows of three overlapping spheres (dem/rigid_clumps.hpp), the
//                         volume of the sphere of their diameter: length / width of the coarse grains
//                         and of the fines, each in [1, 3] (1 = spheres: the baseline)
//   size_spread           each species drawn uniformly in diameter from its sieve cut
//                         [d (1 - w), d (1 + w)] instead of one size; w in [0, 0.2]
//   lab_filling           lab filling: the fill poured through a narrow region on the axis in
//                         FillingSpec::batch_count batches one after another (each let come to
//                         rest; the case's count, 1 = one pour); parameter: pour-region radius /
//                         bin radius in [0.1, 0.9]. Not nested: the stream fill of the baseline
//                         (a wide region, all at once) is no value of this family.
//   hopper_roughness      hopper wall friction separate from the bin's: sliding friction of both
//                         species on the hopper in [0.2, 1.0], and a factor in [0.5, 2.5] on the
//                         case's own hopper rolling-friction coefficients
//   pair_rolling          a fines-coarse rolling-friction coefficient of its own, in [0.1, 1.5]
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "silo/silo_case.hpp"

namespace granary::diagnosis {

using silo::SiloCase;

struct ParameterSpec {
    std::string name;          // e.g. "hopper_sliding_friction"
    std::string unit;          // "" for dimensionless
    std::string description;
    double min = 0.0, max = 1.0;   // physical range; apply() refuses values outside it
};

struct CandidateEffect {
    std::string name;          // registry key, e.g. "hopper_roughness"
    std::string title;         // e.g. "hopper wall roughness"
    std::string description;
    std::vector<ParameterSpec> parameters;   // one or two
    bool available = true;     // false: a slot (listed in reports, never evaluated)
    std::string unavailable_reason;
    // The parameter values at which apply(base, values) reproduces base, or nullopt when the
    // base case is no member of the family (e.g. a stream fill for lab_filling).
    std::function<std::optional<std::vector<double>>(const SiloCase&)> baseline_values_fn;
    std::function<SiloCase(const SiloCase&, const std::vector<double>&)> apply_fn;

    // Throws std::logic_error for an unavailable candidate.
    std::optional<std::vector<double>> baseline_values(const SiloCase& base) const;
    // The base case with the effect switched on at `params`. Throws std::invalid_argument for a
    // wrong count or a value outside its range, std::logic_error for an unavailable candidate.
    // The case name gets no suffix (it still matches its measured mixture).
    SiloCase apply(const SiloCase& base, const std::vector<double>& params) const;
};

// The registry described above.
const std::vector<CandidateEffect>& default_candidates();
// nullptr when no candidate has this name.
const CandidateEffect* find_candidate(std::string_view name, const std::vector<CandidateEffect>& candidates = default_candidates());

// Two candidates switched on together, named "a+b": a's parameters then b's, b applied to a's
// case (the registry's effects set disjoint fields, so the order does not matter), nested where
// both are. Throws std::invalid_argument for a candidate with itself.
CandidateEffect combined_effect(const CandidateEffect& a, const CandidateEffect& b);
// A registry name, or "a+b" of two registry names (combined_effect); nullopt when a name is unknown.
std::optional<CandidateEffect> resolve_candidate(std::string_view name, const std::vector<CandidateEffect>& candidates = default_candidates());

// Where a coarse fit probes one parameter with `count` (>= 1) runs. With the current value
// `current` inside [min, max] (nested families): if current lies in the lowest (highest)
// quarter of the range, the probes spread evenly over the side above (below) it, ending at the
// far end; otherwise both sides get probes in proportion to their length (at least one each),
// the outermost at the range ends. Without a current value (has_current = false): the centres
// of `count` equal parts of [min, max] (0.3 and 0.7 of the way for count = 2), as the range
// ends of a non-nested family are often extreme. Sorted, distinct from current.
std::vector<double> probe_values(const ParameterSpec& parameter, double current, bool has_current, int count);

}  // namespace granary::diagnosis
