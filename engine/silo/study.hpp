#pragma once
// Study files (schema/study-format.md): parse, validate fully, expand the matrix into cases.
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"

namespace granary::silo {

// Bad input: names the offending field (a JSON pointer such as "/matrix/diameter_ratio/1")
// and the reason. Nothing has been changed when this is thrown.
struct StudyError : std::invalid_argument {
    std::string field, reason;
    StudyError(std::string f, std::string r)
        : std::invalid_argument(f + ": " + r), field(std::move(f)), reason(std::move(r)) {}
};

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

Study parse_study(const nlohmann::json& study_file);   // throws StudyError
Study parse_study_text(const std::string& text);       // malformed JSON -> StudyError("/", ...)

// Lossless round trip of a case (the job payload in the queue).
nlohmann::json case_to_json(const SiloCase& c);
SiloCase case_from_json(const nlohmann::json& j);      // throws StudyError

nlohmann::json result_to_json(const SiloResult& r);
SiloResult result_from_json(const nlohmann::json& j);

// Rough particle count of a case, used to refuse cases that would not fit in memory.
long long estimated_particle_count(const SiloCase& c);

}  // namespace granary::silo
