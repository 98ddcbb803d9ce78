#include "catalog/measured_catalog.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "analysis/data_error.hpp"
#include "store/clock.hpp"
#include "common/digest.hpp"
#include "common/errors.hpp"
#include "common/json_fields.hpp"
#include "silo/study.hpp"
#include "catalog/study_catalog.hpp"

namespace granary::server {

using nlohmann::json;

namespace {

constexpr double kMatchTolerance = 1e-6;   // as analysis::match_case and the diagnosis

bool same_mixture(const silo::SiloCase& c, const analysis::MeasuredCase& m) {
    return std::abs(c.diameter_ratio - m.dr) <= kMatchTolerance &&
           std::abs(c.fines_fraction - m.fines_fraction) <= kMatchTolerance;
}

// Where the first row of a mixture is, in the uploaded text's own terms (as DataError names
// fields): "line 5, column " for CSV, "/rows/4/" for JSON.
std::string first_row_of(const MeasuredUpload& up, const std::string& mixture) {
    if (up.format == "json") {
        const json doc = json::parse(up.text);   // parsed fine once already
        const json& rows = doc.at("rows");
        for (std::size_t i = 0; i < rows.size(); ++i)
            if (rows[i].at("mixture") == mixture) return "/rows/" + std::to_string(i) + "/";
        return "/rows/";
    }
    std::istringstream in(up.text);
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        const std::string first = line.substr(0, line.find(','));
        const auto b = first.find_first_not_of(" \t\r\xEF\xBB\xBF"), e = first.find_last_not_of(" \t\r");
        if (number > 1 && b != std::string::npos && first.substr(b, e - b + 1) == mixture)
            return "line " + std::to_string(number) + ", column ";
    }
    return "";
}

std::string cases_list(const std::vector<silo::SiloCase>& cases) {
    std::string out;
    std::set<std::string> seen;
    for (const silo::SiloCase& c : cases) {
        if (!seen.insert(c.name).second) continue;
        char buffer[96];
        std::snprintf(buffer, sizeof buffer, "%sdr %g / fines %g", out.empty() ? "" : ", ", c.diameter_ratio,
                      c.fines_fraction);
        out += buffer;
    }
    return out;
}

// Every measured mixture matches one case of the study, and no case matches two mixtures.
void check_against_study(const MeasuredUpload& up, const analysis::MeasuredDataset& data, const silo::Study& study) {
    for (const analysis::MeasuredCase& m : data.cases) {
        bool matched = std::any_of(study.cases.begin(), study.cases.end(),
                                   [&](const silo::SiloCase& c) { return same_mixture(c, m); });
        if (matched) continue;
        char what[160];
        std::snprintf(what, sizeof what, "mixture %s (dr %g, fines_fraction %g) matches no case of study %s",
                      m.mixture.c_str(), m.dr, m.fines_fraction, study.name.c_str());
        throw bad_request(first_row_of(up, m.mixture) + "dr",
                          std::string(what) + " (its cases: " + cases_list(study.cases) + ")");
    }
    for (const silo::SiloCase& c : study.cases) {
        try {
            analysis::match_case(data, c.diameter_ratio, c.fines_fraction, kMatchTolerance);
        } catch (const analysis::DataError& e) {
            throw bad_request(e.field, "case " + c.name + ": " + e.reason);
        }
    }
}

analysis::MeasuredDataset parse(const MeasuredUpload& up) {
    try {
        if (up.format == "csv") return analysis::parse_measured_csv(up.text);
        check_json_depth(up.text, "body");
        return analysis::parse_measured_json(up.text);
    } catch (const analysis::DataError& e) {
        throw bad_request(e.field, e.reason);
    }
}

json summary_of(const analysis::MeasuredDataset& data, const silo::Study& study) {
    json mixtures = json::array();
    for (const analysis::MeasuredCase& m : data.cases) {
        json quantities = json::object();
        for (const auto& [q, s] : m.series) quantities[std::string(analysis::quantity_name(q))] = s.x.size();
        json matched = nullptr;
        for (const silo::SiloCase& c : study.cases)
            if (same_mixture(c, m)) matched = c.name;
        mixtures.push_back({{"mixture", m.mixture},
                            {"dr", m.dr},
                            {"fines_fraction", m.fines_fraction},
                            {"case", matched},
                            {"quantities", quantities}});
    }
    return mixtures;
}

}  // namespace

std::string MeasuredCatalog::format_of(const std::string& content_type) {
    std::string type = content_type.substr(0, content_type.find(';'));
    while (!type.empty() && type.back() == ' ') type.pop_back();
    for (char& ch : type) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (type == "text/csv") return "csv";
    if (type == "application/json") return "json";
    throw bad_request("Content-Type", "must be text/csv or application/json, not '" + content_type.substr(0, 80) + "'");
}

json MeasuredCatalog::upload(const MeasuredUpload& up) {
    if (!up.source_name.empty()) check_token_text(up.source_name, "file", 255);
    const silo::Study study = StudyCatalog(store_).parsed_study(up.study_id);   // not_found first
    const analysis::MeasuredDataset data = parse(up);
    check_against_study(up, data, study);
    const int version = store_.write([&] {
        Statement next = store_.prepare("SELECT COALESCE(MAX(version), 0) + 1 FROM measured_datasets WHERE study_id = ?");
        next.bind(up.study_id).step();
        const int v = static_cast<int>(next.integer(0));
        store_
            .prepare("INSERT INTO measured_datasets (study_id, source_name, data_json, uploaded_at, version, format,"
                     " source_text, source_sha256) VALUES (?, ?, ?, ?, ?, ?, ?, ?)")
            .bind(up.study_id, up.source_name, analysis::to_json(data).dump(), now_unix(), v, up.format, up.text,
                  sha256_hex(up.text))
            .run();
        return v;
    });
    return measured(up.study_id, version);
}

json MeasuredCatalog::measured(std::int64_t study_id, std::optional<int> version) {
    const silo::Study study = StudyCatalog(store_).parsed_study(study_id);
    return store_.read([&] {
        Statement s = store_.prepare(
            "SELECT id, version, format, source_name, source_sha256, uploaded_at, data_json,"
            " (SELECT COUNT(*) FROM measured_datasets WHERE study_id = ?1) FROM measured_datasets"
            " WHERE study_id = ?1 AND (?2 IS NULL OR version = ?2) ORDER BY version DESC LIMIT 1");
        s.bind(study_id, version);
        if (!s.step())
            throw version ? not_found("version", "study " + std::to_string(study_id) + " has no measured version " +
                                                     std::to_string(*version))
                          : not_found("measured", "no measured data uploaded for study " + std::to_string(study_id));
        const json data = json::parse(s.text(6));
        return json{{"study_id", study_id},
                    {"id", s.integer(0)},
                    {"version", s.integer(1)},
                    {"versions", s.integer(7)},
                    {"format", s.text(2)},
                    {"source_name", s.text(3)},
                    {"source_sha256", s.text(4)},
                    {"uploaded_at", iso8601(s.real(5))},
                    {"mixtures", summary_of(analysis::measured_from_json(data), study)},
                    {"data", data}};
    });
}

std::optional<StoredMeasured> MeasuredCatalog::latest(std::int64_t study_id) {
    Statement s = store_.prepare(
        "SELECT id FROM measured_datasets WHERE study_id = ? ORDER BY version DESC LIMIT 1");
    s.bind(study_id);
    if (!s.step()) return std::nullopt;
    return by_id(s.integer(0));
}

StoredMeasured MeasuredCatalog::by_id(std::int64_t measured_id) {
    Statement s = store_.prepare("SELECT version, data_json FROM measured_datasets WHERE id = ?");
    s.bind(measured_id);
    if (!s.step()) throw not_found("measured_id", "no measured dataset " + std::to_string(measured_id));
    return {measured_id, static_cast<int>(s.integer(0)), analysis::measured_from_json(json::parse(s.text(1)))};
}

}  // namespace granary::server
