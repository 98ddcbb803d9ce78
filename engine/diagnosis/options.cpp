#include "diagnosis/options.hpp"

#include "analysis/field_table.hpp"

namespace granary::diagnosis {

namespace {

using nlohmann::json;
namespace codec = analysis;

// Bounds: what a diagnosis can use (two replicates are the least an error model rests on; more
// runs than these cost hours without changing a verdict).
codec::Table<DiagnosisOptions> options_table() {
    using codec::between;
    using codec::field;
    using codec::interval;
    using O = DiagnosisOptions;
    return {field<O>("/candidates", GRANARY_AT(candidates)),
            field<O>("/held_out_cases", GRANARY_AT(held_out_cases)),
            field<O>("/baseline_replicates", GRANARY_AT(baseline_replicates), between(2, 16)),
            field<O>("/fit_replicates", GRANARY_AT(fit_replicates), between(1, 16)),
            field<O>("/probes_per_parameter", GRANARY_AT(probes_per_parameter), between(1, 8)),
            field<O>("/refine_steps", GRANARY_AT(refine_steps), between(0, 4)),
            field<O>("/max_runs_per_batch", GRANARY_AT(max_runs_per_batch), between(0, 100000)),
            field<O>("/jam_reruns", GRANARY_AT(jam_reruns), between(0, 8)),
            field<O>("/run_budget", GRANARY_AT(run_budget), between(1, 1000)),
            field<O>("/decision_margin", GRANARY_AT(decision_margin), interval(0, 10, true, false)),
            field<O>("/agreement_replicates", GRANARY_AT(agreement_replicates), between(2, 16)),
            field<O>("/two_causes", GRANARY_AT(two_causes)),
            field<O>("/fit_scale", GRANARY_AT(fit_scale), interval(0, 1, true, false)),
            field<O>("/confirm_replicates", GRANARY_AT(confirm_replicates), between(2, 16)),
            field<O>("/seed", GRANARY_AT(seed)),
            field<O>("/improvement_z", GRANARY_AT(improvement_z), interval(0, 10, false, false)),
            field<O>("/distinguish_z", GRANARY_AT(distinguish_z), interval(0, 10, false, false)),
            field<O>("/min_explained_fraction", GRANARY_AT(min_explained_fraction), interval(0, 1, false, false)),
            field<O>("/discrepancy_z", GRANARY_AT(compare.discrepancy_z), interval(0, 10, false, false)),
            field<O>("/early_end", GRANARY_AT(compare.early_end), interval(0, 1, true, true)),
            field<O>("/final_start", GRANARY_AT(compare.final_start), interval(0, 1, true, true)),
            field<O>("/robust_k", GRANARY_AT(compare.robust_k), interval(0, 10, false, false)),
            field<O>("/near_empty_fraction", GRANARY_AT(compare.near_empty_fraction), interval(0, 1, false, false)),
            field<O>("/count_correlated_samples", GRANARY_AT(compare.count_correlated_samples))};
}

const codec::Codec<DiagnosisOptions>& options_codec() {
    static const codec::Codec<DiagnosisOptions> c(options_table());
    return c;
}

// The table's reader names a bad field by a DataError; to the diagnosis it is a bad option.
template <class F>
void as_option_error(F&& read) {
    try {
        read();
    } catch (const analysis::DataError& e) {
        throw DiagnosisError(e.field, e.reason);
    }
}

// What the table cannot say field by field.
void check_relations(const DiagnosisOptions& o) {
    if (o.fit_replicates > o.baseline_replicates)
        throw DiagnosisError("/fit_replicates", "at most baseline_replicates (the candidates reuse the baseline's seeds)");
    if (!(o.compare.early_end < o.compare.final_start))
        throw DiagnosisError("/final_start", "must be above early_end");
    const std::vector<CandidateEffect>& registry = o.registry.empty() ? default_candidates() : o.registry;
    for (std::size_t i = 0; i < o.candidates.size(); ++i)
        if (!find_candidate(o.candidates[i], registry)) {
            std::string known;
            for (const CandidateEffect& e : registry) known += (known.empty() ? "" : ", ") + e.name;
            throw DiagnosisError("/candidates/" + std::to_string(i),
                                 "unknown candidate '" + o.candidates[i] + "'; known: " + known);
        }
}

}  // namespace

DiagnosisOptions options_from_json(const json& object) {
    if (!object.is_object()) throw DiagnosisError("/", "must be a JSON object");
    json given = json::object();
    for (const auto& [key, value] : object.items())
        if (!value.is_null()) given[key] = value;
    DiagnosisOptions o;
    as_option_error([&] { options_codec().read(given, "", o, codec::kCheckedInput); });
    check_relations(o);
    return o;
}

json options_to_json(const DiagnosisOptions& o) { return options_codec().write(o); }

void check_options(const DiagnosisOptions& o) {
    // Each value through the table's own bounds: written, then read back strictly.
    DiagnosisOptions copy;
    as_option_error([&] { options_codec().read(options_codec().write(o), "", copy, codec::kCheckedInput); });
    check_relations(o);
}

std::vector<std::string> option_keys() {
    std::vector<std::string> keys;
    for (const auto& f : options_codec().fields()) keys.push_back(f.path.substr(1));
    return keys;
}

}  // namespace granary::diagnosis
