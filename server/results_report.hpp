#pragma once
// A study's results per case: flow rate +- spread over replicates, Beverloo prediction, jam,
// porosity and the mean segregation curve; as JSON, CSV, and the three SVG plots.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "store.hpp"

namespace granary::server {

// Over the replicates that measured the quantity. spread: sample standard deviation (n >= 2).
struct Stats {
    int n = 0;
    double mean = 0.0, spread = 0.0, min = 0.0, max = 0.0;
};
Stats stats_of(const std::vector<double>& values);

struct SegregationPoint {
    double cumulative_mass_ratio = 0.0;   // M / M0
    double fines_ratio = 0.0;             // phi_F / phi_F0
    double fines_ratio_spread = 0.0;      // over replicates; 0 with one
};

struct CaseResults {
    std::string name;
    double diameter_ratio = 0.0, fines_fraction = 0.0;
    int replicates = 0, replicates_done = 0, jammed_replicates = 0;
    std::vector<std::int64_t> job_ids, done_job_ids;
    std::vector<double> flow_rate_kg_s, beverloo_kg_s, porosity, bulk_density_kg_m3, arteaga_tuzun_limit;
    std::vector<std::vector<SegregationPoint>> segregation_by_replicate;
    std::vector<SegregationPoint> mean_segregation() const;
};

class ResultsReport {
public:
    // Throws ServiceError(not_found) for an unknown study.
    static ResultsReport load(Store& store, std::int64_t study_id);

    nlohmann::json to_json() const;
    std::string cases_csv() const;          // one row per case
    std::string segregation_csv() const;    // one row per case and sample of the mean curve
    // name: "discharge", "segregation" or "flowrate". Throws ServiceError(not_found).
    std::string plot_svg(Store& store, std::string_view name) const;

    const std::vector<CaseResults>& cases() const { return cases_; }
    static const std::vector<std::string>& plot_names();

private:
    std::string discharge_svg(Store& store) const;
    std::string segregation_svg() const;
    std::string flowrate_svg() const;

    std::int64_t study_id_ = 0;
    std::string study_name_;
    std::vector<CaseResults> cases_;
};

}  // namespace granary::server
