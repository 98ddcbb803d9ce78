#pragma once
// What the web page (server/web/, compiled in) needs beyond the API's other routes: its files,
// served from memory, and two JSON views the page draws from (a study's matrix table, a job's
// time series and segregation curve).
#include <cstdint>
#include <string_view>

#include <nlohmann/json.hpp>

#include "store/store.hpp"

namespace granary::server {

struct WebAsset {
    std::string_view name, content_type, body;
};

// The page's file at a request path ("/" is index.html); nullptr when the path is none of them.
const WebAsset* find_web_asset(std::string_view path);
// Served with every page file: scripts, styles and data only from this server, no inline script,
// no framing, so a study name or error the page shows can never run as code.
std::string_view web_content_security_policy();

// {"study_id", "axes": [JSON pointer...], "cases": [{"case", "values": [one per axis]}]}, one entry
// per case name (replicates share a matrix point). not_found for an unknown study.
nlohmann::json study_matrix_json(Store& store, std::int64_t study_id);
// A done job's series: {"job_id", "case", "replicate", "species": [name...],
//  "time_s": [...], "discharged_kg": [...], "inside_kg": [...] (sums over species),
//  "discharged_kg_by_species": [[...]...], "inside_kg_by_species": [[...]...],
//  "flow": {"rate_kg_s", "intercept_kg", "window_start_s", "window_end_s", "valid"},
//  "segregation": [{"cumulative_mass_ratio", "fines_ratio", "mass_kg"}...]}.
// not_found, or conflict naming the state while the job has no result.
nlohmann::json job_series_json(Store& store, std::int64_t job_id);

}  // namespace granary::server
