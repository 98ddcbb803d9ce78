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

struct Study {
    std::string name;
    nlohmann::json source;          // the study file as submitted
    std::vector<SiloCase> cases;    // one per matrix point and replicate
    // The matrix axes (JSON pointers of study fields, in case-name order) and, per case, the
    // value each axis gave it: what a results table shows as its columns. Empty without a matrix.
    std::vector<std::string> matrix_axes;
    std::vector<std::vector<nlohmann::json>> matrix_values;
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
