#pragma once
// Measured lab data per study (POST/GET /api/studies/{id}/measured): parsed and validated by
// analysis::measured_data, checked against the study's cases (every measured mixture must
// match a case by diameter ratio and fines fraction), stored as a new version. Nothing is
// stored when any check fails.
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "analysis/measured_data.hpp"
#include "store/store.hpp"

namespace granary::server {

struct MeasuredUpload {
    std::int64_t study_id = 0;
    std::string text;            // the body
    std::string format;          // "csv" or "json"
    std::string source_name;     // file name, '' if none
};

struct StoredMeasured {
    std::int64_t id = 0;
    int version = 0;
    analysis::MeasuredDataset data;
};

class MeasuredCatalog {
public:
    explicit MeasuredCatalog(Store& store) : store_(store) {}

    // The stored version's summary (see measured()). Throws ServiceError: bad_request naming
    // the row and column ("line 7, column y", "/rows/6/y") or "dataset", not_found.
    nlohmann::json upload(const MeasuredUpload& upload);
    // {"study_id", "id", "version", "versions", "format", "source_name", "source_sha256",
    //  "uploaded_at", "mixtures": [{"mixture", "dr", "fines_fraction", "case", "quantities": {q: n}}],
    //  "data": analysis::to_json}; the latest version unless one is given. not_found when none.
    nlohmann::json measured(std::int64_t study_id, std::optional<int> version = std::nullopt);
    // The latest version, nullopt when the study has none.
    std::optional<StoredMeasured> latest(std::int64_t study_id);
    StoredMeasured by_id(std::int64_t measured_id);

    // "csv" for text/csv, "json" for application/json (parameters such as charset ignored).
    static std::string format_of(const std::string& content_type);

private:
    Store& store_;
};

}  // namespace granary::server
