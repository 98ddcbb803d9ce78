// The diagnosis options' one field table: what it reads, writes into the report and refuses.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "diagnosis/options.hpp"

using namespace granary::diagnosis;
using nlohmann::json;

namespace {

// Every option set to a value other than its default.
json non_default_options() {
    return {{"candidates", {"pair_rolling", "size_spread"}},
            {"held_out_cases", {"b"}},
            {"baseline_replicates", 5},
            {"fit_replicates", 3},
            {"probes_per_parameter", 3},
            {"refine_steps", 2},
            {"max_runs_per_batch", 7},
            {"jam_reruns", 1},
            {"run_budget", 25},
            {"decision_margin", 0.5},
            {"agreement_replicates", 4},
            {"two_causes", false},
            {"fit_scale", 0.25},
            {"confirm_replicates", 3},
            {"seed", 42},
            {"improvement_z", 3.0},
            {"distinguish_z", 1.5},
            {"min_explained_fraction", 0.6},
            {"discrepancy_z", 1.645},
            {"early_end", 0.25},
            {"final_start", 0.7},
            {"robust_k", 2.5},
            {"near_empty_fraction", 0.3},
            {"count_correlated_samples", true}};
}

std::string refused_field(const json& options) {
    try {
        options_from_json(options);
    } catch (const DiagnosisError& e) {
        return e.field;
    }
    return "(accepted)";
}

}  // namespace

TEST(DiagnosisOptions, EveryOptionRoundTripsThroughTheReport) {
    const json given = non_default_options();
    const DiagnosisOptions o = options_from_json(given);
    const json reported = options_to_json(o);
    EXPECT_EQ(reported, given);
    EXPECT_EQ(options_to_json(options_from_json(reported)), reported);
    std::vector<std::string> keys;
    for (const auto& [key, value] : given.items()) keys.push_back(key);
    std::vector<std::string> table = option_keys();
    std::sort(keys.begin(), keys.end());
    std::sort(table.begin(), table.end());
    EXPECT_EQ(table, keys) << "the test sets every option of the table";
    EXPECT_EQ(o.max_runs_per_batch, 7);
    EXPECT_EQ(o.compare.robust_k, 2.5);
    EXPECT_EQ(o.seed, 42u);
}

TEST(DiagnosisOptions, AbsentOrNullKeepTheDefaults) {
    const DiagnosisOptions defaults;
    EXPECT_EQ(options_to_json(options_from_json(json::object())), options_to_json(defaults));
    EXPECT_EQ(options_from_json({{"refine_steps", nullptr}}).refine_steps, defaults.refine_steps);
}

TEST(DiagnosisOptions, EachBadOptionIsRefusedNamingItsField) {
    const std::vector<std::pair<json, std::string>> bad = {
        {{{"colour", "red"}}, "/colour"},
        {{{"candidates", "pair_rolling"}}, "/candidates"},
        {{{"candidates", {"pair_rolling", "telepathy"}}}, "/candidates/1"},
        {{{"held_out_cases", {"a", 3}}}, "/held_out_cases/1"},
        {{{"baseline_replicates", 1}}, "/baseline_replicates"},
        {{{"baseline_replicates", 17}}, "/baseline_replicates"},
        {{{"fit_replicates", 0}}, "/fit_replicates"},
        {{{"fit_replicates", 3}, {"baseline_replicates", 2}}, "/fit_replicates"},
        {{{"probes_per_parameter", 9}}, "/probes_per_parameter"},
        {{{"refine_steps", -1}}, "/refine_steps"},
        {{{"max_runs_per_batch", 2.5}}, "/max_runs_per_batch"},
        {{{"jam_reruns", 9}}, "/jam_reruns"},
        {{{"jam_reruns", -1}}, "/jam_reruns"},
        {{{"run_budget", 0}}, "/run_budget"},
        {{{"run_budget", 1.5}}, "/run_budget"},
        {{{"run_budget", "forty"}}, "/run_budget"},
        {{{"run_budget", 1001}}, "/run_budget"},
        {{{"decision_margin", 0}}, "/decision_margin"},
        {{{"decision_margin", 11}}, "/decision_margin"},
        {{{"agreement_replicates", 1}}, "/agreement_replicates"},
        {{{"agreement_replicates", 17}}, "/agreement_replicates"},
        {{{"agreement_replicates", "six"}}, "/agreement_replicates"},
        {{{"fit_scale", 0}}, "/fit_scale"},
        {{{"fit_scale", 1.5}}, "/fit_scale"},
        {{{"confirm_replicates", 1}}, "/confirm_replicates"},
        {{{"seed", "one"}}, "/seed"},
        {{{"seed", -1}}, "/seed"},
        {{{"improvement_z", 11}}, "/improvement_z"},
        {{{"distinguish_z", -0.5}}, "/distinguish_z"},
        {{{"min_explained_fraction", 2}}, "/min_explained_fraction"},
        {{{"discrepancy_z", "high"}}, "/discrepancy_z"},
        {{{"early_end", 0}}, "/early_end"},
        {{{"final_start", 1}}, "/final_start"},
        {{{"early_end", 0.6}, {"final_start", 0.5}}, "/final_start"},
        {{{"robust_k", -1}}, "/robust_k"},
        {{{"near_empty_fraction", 1.5}}, "/near_empty_fraction"},
        {{{"count_correlated_samples", 1}}, "/count_correlated_samples"},
    };
    for (const auto& [options, field] : bad) EXPECT_EQ(refused_field(options), field) << options.dump();
    EXPECT_EQ(refused_field(json::array()), "/");
}

TEST(DiagnosisOptions, TheCheckRefusesWhatTheTableRefuses) {
    DiagnosisOptions o;
    EXPECT_NO_THROW(check_options(o));
    o.probes_per_parameter = 0;
    try {
        check_options(o);
        ADD_FAILURE() << "probes_per_parameter = 0 accepted";
    } catch (const DiagnosisError& e) {
        EXPECT_EQ(e.field, "/probes_per_parameter");
        EXPECT_FALSE(e.reason.empty());
    }
    o = {};
    o.compare.robust_k = std::nan("");
    EXPECT_THROW(check_options(o), DiagnosisError);
    o = {};
    o.candidates = {"nope"};
    EXPECT_THROW(check_options(o), DiagnosisError);
}
