#pragma once
// The options of a diagnosis. One field table (options.cpp) reads them from a JSON object,
// writes them into the report and checks them: an option is accepted, reported and bounded in
// one place. A bad option is a DiagnosisError naming its field.
#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "diagnosis/candidate_effects.hpp"
#include "diagnosis/comparison.hpp"

namespace granary::diagnosis {

// Bad input to a diagnosis. `field` is a JSON pointer into the options ("/fit_replicates",
// "/candidates/1"), or "measured" when the measured data cannot be matched with the cases.
struct DiagnosisError : std::invalid_argument {
    std::string field, reason;
    DiagnosisError(std::string f, std::string r)
        : std::invalid_argument(f + ": " + r), field(std::move(f)), reason(std::move(r)) {}
};

struct DiagnosisOptions {
    std::vector<CandidateEffect> registry;     // empty: default_candidates(); not an option of the JSON form
    std::vector<std::string> candidates;       // names to evaluate; empty: every available one
    std::vector<std::string> held_out_cases;   // case names; empty: every second matched case
                                               // (2nd, 4th, ...) is held out, the rest train
    // A lean start (2 baseline replicates, 1 per probe) and replicates added where a decision is
    // close (decision_margin 1.5): on the twin experiments this names the hidden cause more often,
    // in half the runs, than 4 and 2 replicates with every decision left as the fixed stages leave
    // it (README, "Diagnosis").
    int baseline_replicates = 2;               // >= 2: the error model comes from their spread
    // Per probe and per held-out evaluation; <= baseline_replicates. A candidate's replicate r
    // runs with the seed of the baseline's replicate r and is scored against the baseline's
    // first fit_replicates runs (common random numbers: a paired comparison).
    int fit_replicates = 1;
    int probes_per_parameter = 2;
    int refine_steps = 1;                      // parabolic refinements per parameter (0: grid only)
    std::uint64_t seed = 1;                    // replicate r runs with seed + r, for every model
    double improvement_z = 2.326;              // held-out improvement must exceed z x its noise
    double distinguish_z = 2.0;                // best vs runner-up: below this they are not told apart
    double min_explained_fraction = 0.5;       // see CandidateResult::explains
    int max_runs_per_batch = 0;                // 0: a stage's runs in one batch
    // A run whose discharge jams (no flow rate, no full curve) is run again with another seed, up
    // to this many times: a jam of a small outlet is a rare event of one seed, and a model
    // evaluation that rests on one run would otherwise be lost to it (scored as infinitely bad).
    int jam_reruns = 2;
    // Sequential design (sequential.hpp): after the fixed stages, replicates are added where a
    // decision's z lies within decision_margin of its threshold, while the diagnosis's runs (the
    // fixed stages' included) stay within run_budget; the fixed stages are never cut.
    int run_budget = 40;
    double decision_margin = 1.5;
    // A baseline within noise is taken for agreement only from this many replicates on: with
    // fewer, the uncertainty of the spread itself hides real discrepancies (bench/effect_size at
    // the twin scale: a rough hopper is significant in 2 of 16 draws against 2 baseline
    // replicates, in 16 of 16 against 6; nothing hidden, in none at any count). So the baseline
    // gets its replicates before any candidate is fitted, and a baseline clearly within noise at
    // this count ends the diagnosis there: no run is spent on the candidates.
    int agreement_replicates = 6;
    // Two causes at once (two_causes.hpp): the two best candidates that beat noise tried together.
    bool two_causes = true;
    // Below 1: diagnose_across_scales (scale_transfer.hpp) fits on the cases shrunk to this
    // share of their fill and confirms at their own scale with confirm_replicates runs per case
    // and model. diagnose() itself runs at the cases' scale.
    double fit_scale = 1.0;
    int confirm_replicates = 2;
    // discrepancy_z, early_end, final_start, robust_k, near_empty_fraction and
    // count_correlated_samples are options; match_tolerance and the spread floors are the error
    // model's constants. spread_from is set by the diagnosis.
    CompareOptions compare;
    const std::atomic<bool>* stop_requested = nullptr;   // checked between batches
};

// Reads the options of a JSON object: keys absent or null keep their defaults; an unknown key,
// a wrong type, a value out of bounds or options that contradict each other throw DiagnosisError.
DiagnosisOptions options_from_json(const nlohmann::json& object);
// Every option of the table, as options_from_json reads it back.
nlohmann::json options_to_json(const DiagnosisOptions& options);
// Throws DiagnosisError for an option out of its bounds, fit_replicates above
// baseline_replicates, early_end not below final_start, or a candidate not in the registry.
void check_options(const DiagnosisOptions& options);
// The keys of the JSON form, in table order.
std::vector<std::string> option_keys();

}  // namespace granary::diagnosis
