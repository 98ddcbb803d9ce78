#pragma once
// Plain-text tables of the API's JSON for the terminal.
#include <string>

#include <nlohmann/json.hpp>

namespace granary::client {

std::string format_studies(const nlohmann::json& list);        // GET /api/studies
std::string format_study(const nlohmann::json& study);         // GET /api/studies/{id}
std::string format_job(const nlohmann::json& job);             // GET /api/jobs/{id}
std::string format_results(const nlohmann::json& results);     // GET /api/studies/{id}/results
std::string format_measured(const nlohmann::json& measured);   // GET /api/studies/{id}/measured
std::string format_diagnosis_progress(const nlohmann::json& d);   // one line: status, stage, runs, message
std::string format_diagnosis(const nlohmann::json& diagnosis);    // GET /api/diagnoses/{id}
std::string format_diagnoses(const nlohmann::json& list);         // GET /api/studies/{id}/diagnoses
std::string format_duration(double seconds);                   // "1 h 05 min", "42 s"

}  // namespace granary::client
