#include "api/web_views.hpp"

#include "granary_web_assets.hpp"
#include "catalog/study_catalog.hpp"

namespace granary::server {

using nlohmann::json;

const WebAsset* find_web_asset(std::string_view path) {
    static const std::vector<WebAsset> assets = [] {
        std::vector<WebAsset> out;
        for (const auto& a : generated::kWebAssets) out.push_back({a.name, a.content_type, a.body});
        return out;
    }();
    if (path == "/") path = "/index.html";
    if (!path.starts_with("/")) return nullptr;
    path.remove_prefix(1);
    for (const WebAsset& a : assets)
        if (a.name == path) return &a;
    return nullptr;
}

std::string_view web_content_security_policy() {
    return "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data: blob:; connect-src 'self'; "
           "base-uri 'none'; form-action 'none'; frame-ancestors 'none'";
}

json study_matrix_json(Store& store, std::int64_t study_id) {
    const silo::Study study = store.read([&] { return StudyCatalog(store).parsed_study(study_id); });
    json cases = json::array();
    std::string last;
    for (std::size_t i = 0; i < study.cases.size(); ++i) {
        if (study.cases[i].name == last) continue;   // the next replicate of the same point
        last = study.cases[i].name;
        cases.push_back({{"case", last},
                         {"values", i < study.axis_values.size() ? json(study.axis_values[i]) : json::array()}});
    }
    json pointers = json::array();
    for (const silo::StudyAxis& a : study.axes) pointers.push_back(a.pointer);
    return {{"study_id", study_id}, {"axes", pointers}, {"cases", cases}};
}

json job_series_json(Store& store, std::int64_t job_id) {
    const silo::SiloResult r = StudyCatalog(store).done_result(job_id);
    json species = json::array();
    for (const auto& f : r.fill) species.push_back(f.name);
    json time = json::array(), discharged = json::array(), inside = json::array();
    json discharged_by(json::array()), inside_by(json::array());
    for (std::size_t k = 0; k < r.fill.size(); ++k) {
        discharged_by.push_back(json::array());
        inside_by.push_back(json::array());
    }
    for (const auto& t : r.series) {
        double d = 0.0, m = 0.0;
        for (double v : t.discharged_kg) d += v;
        for (double v : t.inside_kg) m += v;
        time.push_back(t.time_s);
        discharged.push_back(d);
        inside.push_back(m);
        for (std::size_t k = 0; k < r.fill.size(); ++k) {
            discharged_by[k].push_back(k < t.discharged_kg.size() ? json(t.discharged_kg[k]) : json(nullptr));
            inside_by[k].push_back(k < t.inside_kg.size() ? json(t.inside_kg[k]) : json(nullptr));
        }
    }
    json segregation = json::array();
    for (const auto& s : r.segregation)
        segregation.push_back({{"cumulative_mass_ratio", s.cumulative_mass_ratio},
                               {"fines_ratio", s.fines_ratio},
                               {"mass_kg", s.mass_kg}});
    return {{"job_id", job_id},
            {"case", r.case_name},
            {"replicate", r.replicate},
            {"species", species},
            {"time_s", time},
            {"discharged_kg", discharged},
            {"inside_kg", inside},
            {"discharged_kg_by_species", discharged_by},
            {"inside_kg_by_species", inside_by},
            {"flow",
             {{"rate_kg_s", r.flow.rate_kg_s},
              {"intercept_kg", r.flow.intercept_kg},
              {"window_start_s", r.flow.window_start_s},
              {"window_end_s", r.flow.window_end_s},
              {"valid", r.flow.valid}}},
            {"segregation", segregation}};
}

}  // namespace granary::server
