#include "store/result_store.hpp"

#include <cmath>

#include "store/clock.hpp"
#include "silo/result_json.hpp"
#include "silo/study.hpp"

namespace granary::server {

namespace {

// NaN or infinity is stored as NULL ("not measured"), never as a bogus number.
std::optional<double> finite(double x) {
    if (std::isfinite(x)) return x;
    return std::nullopt;
}

std::string finite_json_array(const std::vector<double>& values) {
    nlohmann::json a = nlohmann::json::array();
    for (double v : values) a.push_back(std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr));
    return a.dump();
}

std::vector<double> doubles_from_json(const std::string& text) {
    std::vector<double> out;
    for (const auto& v : nlohmann::json::parse(text)) out.push_back(v.is_number() ? v.get<double>() : NAN);
    return out;
}

}  // namespace

void ResultStore::save(std::int64_t job_id, std::int64_t attempt_id, const silo::SiloResult& r) {
    nlohmann::json record = silo::result_to_json(r);
    if (record.contains("series") && record["series"].is_array()) record["series"] = nlohmann::json::array();

    store_.prepare("DELETE FROM results WHERE job_id = ?").bind(job_id).run();   // samples cascade
    store_
        .prepare(
            "INSERT INTO results (job_id, attempt_id, flow_rate_kg_s, flow_valid, flow_r_squared, beverloo_kg_s,"
            " arteaga_tuzun_limit, jammed, mass_left_kg, porosity, bulk_density_kg_m3, particle_count,"
            " fill_time_s, settle_time_s, discharge_time_s, steps, wall_seconds, result_json, created_at)"
            " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)")
        .bind(job_id, attempt_id, r.flow.valid ? finite(r.flow.rate_kg_s) : std::nullopt, r.flow.valid, finite(r.flow.r_squared),
              finite(r.beverloo_kg_s), finite(r.arteaga_tuzun_limit), r.jammed, finite(r.mass_left_kg),
              finite(r.porosity), finite(r.bulk_density_kg_m3), r.particle_count, finite(r.fill_time_s),
              finite(r.settle_time_s), finite(r.discharge_time_s), r.steps, finite(r.wall_seconds),
              record.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), now_unix())
        .run();

    Statement seg = store_.prepare(
        "INSERT INTO segregation_samples (job_id, idx, mass_kg, fines_fraction, fines_ratio, cumulative_mass_ratio)"
        " VALUES (?, ?, ?, ?, ?, ?)");
    for (std::size_t i = 0; i < r.segregation.size(); ++i) {
        const auto& s = r.segregation[i];
        seg.reset();
        seg.bind(job_id, i, finite(s.mass_kg), finite(s.fines_fraction), finite(s.fines_ratio),
                 finite(s.cumulative_mass_ratio))
            .run();
    }

    Statement sample = store_.prepare(
        "INSERT INTO time_samples (job_id, idx, time_s, discharged_kg, inside_kg, particles_inside)"
        " VALUES (?, ?, ?, ?, ?, ?)");
    for (std::size_t i = 0; i < r.series.size(); ++i) {
        const auto& s = r.series[i];
        sample.reset();
        sample
            .bind(job_id, i, finite(s.time_s), finite_json_array(s.discharged_kg), finite_json_array(s.inside_kg),
                  s.particles_inside)
            .run();
    }
}

std::optional<silo::SiloResult> ResultStore::load(std::int64_t job_id) {
    Statement row = store_.prepare("SELECT result_json FROM results WHERE job_id = ?");
    row.bind(job_id);
    if (!row.step()) return std::nullopt;
    silo::SiloResult r = silo::result_from_json(nlohmann::json::parse(row.text(0)));
    r.series.clear();
    Statement series = store_.prepare(
        "SELECT time_s, discharged_kg, inside_kg, particles_inside FROM time_samples WHERE job_id = ? ORDER BY idx");
    series.bind(job_id);
    while (series.step()) {
        silo::TimeSample s;
        s.time_s = series.opt_real(0).value_or(NAN);
        s.discharged_kg = doubles_from_json(series.text(1));
        s.inside_kg = doubles_from_json(series.text(2));
        s.particles_inside = series.integer(3);
        r.series.push_back(std::move(s));
    }
    return r;
}

}  // namespace granary::server
