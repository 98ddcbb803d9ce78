#pragma once
// A study's results per case and replicate: flow rate +- sample standard deviation over
// replicates, Beverloo prediction, jam, porosity and the segregation curves; as JSON, long-format
// CSVs (server/API.md, "Result files"), and the three plots as SVG, PNG or their data as CSV.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "silo/silo_result.hpp"
#include "store/store.hpp"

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

// One job of the study: a case at one replicate.
struct RunResults {
    std::int64_t job_id = 0;
    int replicate = 0;
    std::uint64_t seed = 0;
    std::string state;                        // queued, running, done, failed, cancelled
    std::optional<silo::SiloResult> result;   // done jobs; absent quantities are NaN
};

struct CaseResults {
    std::string name;
    double diameter_ratio = 0.0;              // 0: one species (no DR)
    double fines_fraction = 0.0;
    std::vector<nlohmann::json> axis_values;  // one per StudyAxes::extra axis
    std::vector<RunResults> runs;             // by replicate
    int replicates() const { return static_cast<int>(runs.size()); }
    int replicates_done() const;
    int replicates_unfinished() const;        // queued or running
    int jammed_replicates() const;
    bool one_species() const { return diameter_ratio <= 0.0; }
    // Finite values over the done replicates (flow rate: valid fits only).
    std::vector<double> flow_rate_kg_s() const, beverloo_kg_s() const, porosity() const, bulk_density_kg_m3() const;
    std::vector<std::vector<SegregationPoint>> segregation_by_replicate() const;
    std::vector<SegregationPoint> mean_segregation() const;
};

// The columns that say which case a row is: the matrix axes beyond DR and fines fraction
// (which every row carries), named as the study's axes are.
struct StudyAxes {
    std::vector<std::string> extra;   // e.g. "coarse_hopper.rolling_friction"
};

class ResultsReport {
public:
    // Throws ServiceError(not_found) for an unknown study.
    static ResultsReport load(Store& store, std::int64_t study_id);

    nlohmann::json to_json() const;
    std::string cases_csv() const;          // a row per case and replicate, and a mean row per case
    std::string segregation_csv() const;    // a row per sample of each replicate's curve and of the mean curve
    // One job's mass vs time, its rows carrying case, replicate and axes. Throws
    // ServiceError(not_found) for an unknown job, (conflict) while it is not done.
    static std::string timeseries_csv(Store& store, std::int64_t job_id);

    // name: "discharge", "segregation" or "flowrate"; format: "svg", "png" or "csv" (the plotted
    // data). Throws ServiceError(not_found) for another name, (bad_request) for another format.
    std::string plot(Store& store, std::string_view name, std::string_view format) const;
    static const std::vector<std::string>& plot_names();
    static std::string plot_content_type(std::string_view format);

    const std::vector<CaseResults>& cases() const { return cases_; }
    const StudyAxes& axes() const { return axes_; }
    bool finished() const;   // no job queued or running

private:
    struct PlotData;
    PlotData discharge_plot(Store& store) const;
    PlotData segregation_plot() const;
    PlotData flowrate_plot() const;

    std::int64_t study_id_ = 0;
    std::string study_name_;
    StudyAxes axes_;
    std::vector<CaseResults> cases_;
};

}  // namespace granary::server
