#pragma once
// Study files (schema/study-format.md): parse, validate fully, expand the matrix into cases.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/data_error.hpp"
#include "silo/silo_case.hpp"

namespace granary::silo {

// Bad input: names the offending field (a JSON pointer such as "/matrix/diameter_ratio/1")
// and the reason. Nothing has been changed when this is thrown. The strict JSON reader's
// error (analysis/field_table.hpp), which every check of a study file throws.
using StudyError = analysis::DataError;

// A matrix axis as the results name it: "diameter_ratio", "fines_fraction", or the last two
// tokens of its pointer ("coarse_hopper.rolling_friction", as in case names).
struct StudyAxis {
    std::string name;
    std::string pointer;            // "/particles/diameter_ratio", "/contact/coarse_hopper/rolling_friction"
    nlohmann::json values;          // as the file lists them
};

struct Study {
    std::string name;
    nlohmann::json source;          // the study file as submitted
    std::vector<SiloCase> cases;    // one per matrix point and replicate
    std::vector<StudyAxis> axes;    // in expansion order (DR, fines fraction, pointer axes by key)
    std::vector<std::vector<nlohmann::json>> axis_values;   // per case, its value on each axis
};

// The most threads a case may ask for: more only crash the OpenMP runtime.
inline constexpr int kMaxThreads = 1024;

// What a case can cost, as an upper bound: the particles its fill plans (clump members
// included), times the steps its phase time limits allow at its time step.
struct CaseCost {
    long long particles = 0;
    double steps = 0.0;              // (max_fill + max_settle + max_discharge time) / time step
    double particle_steps = 0.0;     // particles x steps
};
CaseCost estimated_cost(const SiloCase& c);

// Default cap on a case's particle-steps, at submission (granary-server max_particle_steps,
// granary run --max-particle-steps). At the engine's 2-5 M particle-steps per second on a core,
// 1e13 is one to two months of a core: above every shipped study (the costliest, a full-size
// thesis case, is estimated at 4.5e12; calibration 2.6e12; quick 4e9), below a case that could
// never finish.
inline constexpr double kDefaultMaxParticleSteps = 1e13;

// Checks beyond the file itself, chosen by whoever accepts the study.
struct StudyLimits {
    double max_particle_steps = 0.0;   // refuse a case whose estimated_cost is above; 0: no limit
};

// Throw StudyError. A stored study is re-read without limits, as it was accepted.
Study parse_study(const nlohmann::json& study_file, const StudyLimits& limits = {});
Study parse_study_text(const std::string& text, const StudyLimits& limits = {});   // malformed JSON -> "/"

// The case at `factor` (0, 1] of its fill: fill mass x factor, bin, hopper and insertion region
// x factor^(1/3), the outlet kept (as run.scale with scale_geometry; scale multiplied by factor,
// scale_geometry set). Throws StudyError for a factor out of range or STL walls.
SiloCase rescaled(const SiloCase& c, double factor);

// Every leaf a study file may set, as a JSON pointer ("/geometry/bin_diameter_m").
std::vector<std::string> study_field_paths();

// Rough particle count of a case, used to refuse cases that would not fit in memory.
long long estimated_particle_count(const SiloCase& c);

}  // namespace granary::silo
