#pragma once
// The confusion matrix of bench/diagnosis_power: what each diagnosis concluded against what was
// hidden in its "measured" data. Header-only, so the tally is unit-tested without the engine.
#include <algorithm>
#include <array>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace granary::bench {

// "baseline": nothing hidden; "a+b": two effects hidden together.
inline const std::string kNothingHidden = "baseline";

enum class PowerOutcome {
    right,              // the hidden cause named alone (two hidden: both named together);
                        // nothing hidden: no significant discrepancy
    wrong_cause,        // another cause named, or two that leave out the hidden one, or the
                        // hidden one together with one that is not hidden
    cannot_tell_apart,  // the hidden cause and another, not told apart (two hidden: the two)
    one_of_two,         // two hidden, one of them named (alone, or with one not hidden)
    unexplained,        // a discrepancy no candidate explains
    missed,             // an effect hidden, yet no significant discrepancy
    false_alarm,        // nothing hidden, yet a discrepancy (explained or not)
};
constexpr std::array<PowerOutcome, 7> kPowerOutcomes = {PowerOutcome::right,       PowerOutcome::wrong_cause,
                                                        PowerOutcome::cannot_tell_apart, PowerOutcome::one_of_two,
                                                        PowerOutcome::unexplained, PowerOutcome::missed,
                                                        PowerOutcome::false_alarm};

inline std::string outcome_name(PowerOutcome o) {
    switch (o) {
        case PowerOutcome::right: return "right";
        case PowerOutcome::wrong_cause: return "wrong_cause";
        case PowerOutcome::cannot_tell_apart: return "cannot_tell_apart";
        case PowerOutcome::one_of_two: return "one_of_two";
        case PowerOutcome::unexplained: return "unexplained";
        case PowerOutcome::missed: return "missed";
        case PowerOutcome::false_alarm: return "false_alarm";
    }
    return "?";
}

// The effects of a hidden name: "a" or "a+b".
inline std::vector<std::string> hidden_effects_of(const std::string& hidden) {
    const std::size_t plus = hidden.find('+');
    if (plus == std::string::npos) return {hidden};
    return {hidden.substr(0, plus), hidden.substr(plus + 1)};
}

// `verdict` as diagnosis::verdict_name writes it; `causes` the report's.
inline PowerOutcome classify(const std::string& hidden, const std::string& verdict, const std::vector<std::string>& causes) {
    if (verdict != "no_significant_discrepancy" && verdict != "unexplained" && verdict != "cause_named" &&
        verdict != "cannot_tell_apart" && verdict != "causes_together")
        throw std::invalid_argument("unknown verdict '" + verdict + "'");
    if (hidden == kNothingHidden) return verdict == "no_significant_discrepancy" ? PowerOutcome::right : PowerOutcome::false_alarm;
    if (verdict == "no_significant_discrepancy") return PowerOutcome::missed;
    if (verdict == "unexplained") return PowerOutcome::unexplained;
    const std::vector<std::string> effects = hidden_effects_of(hidden);
    std::size_t named_hidden = 0;
    for (const std::string& e : effects) named_hidden += std::count(causes.begin(), causes.end(), e) > 0;
    const bool only_hidden = named_hidden == causes.size();
    if (effects.size() == 1) {
        if (named_hidden == 0) return PowerOutcome::wrong_cause;
        if (verdict == "cause_named") return only_hidden ? PowerOutcome::right : PowerOutcome::wrong_cause;
        return verdict == "cannot_tell_apart" ? PowerOutcome::cannot_tell_apart : PowerOutcome::wrong_cause;
    }
    if (named_hidden == 0) return PowerOutcome::wrong_cause;
    if (named_hidden == 1) return PowerOutcome::one_of_two;
    return verdict == "causes_together" ? PowerOutcome::right : PowerOutcome::cannot_tell_apart;
}

struct PowerRow {
    std::map<PowerOutcome, int> counts;
    int experiments = 0, runs = 0;
    double wall_seconds = 0.0;
};

// Rows by hidden effect from the results file's records ({"hidden", "verdict", "causes", "runs",
// "wall_seconds"}); records of another configuration than `config` (when not empty) are left out.
inline std::map<std::string, PowerRow> tally(const std::vector<nlohmann::json>& records, const std::string& config = "") {
    std::map<std::string, PowerRow> rows;
    for (const nlohmann::json& r : records) {
        if (!config.empty() && r.value("config", "") != config) continue;
        PowerRow& row = rows[r.at("hidden").get<std::string>()];
        row.counts[classify(r.at("hidden"), r.at("verdict"), r.at("causes").get<std::vector<std::string>>())] += 1;
        row.experiments += 1;
        row.runs += r.at("runs").get<int>();
        row.wall_seconds += r.at("wall_seconds").get<double>();
    }
    return rows;
}

// The table: one row per hidden effect, a column per outcome, then the mean runs and wall time
// per diagnosis.
inline std::string table_text(const std::map<std::string, PowerRow>& rows) {
    std::string out = "hidden              n";
    for (PowerOutcome o : kPowerOutcomes) {
        char col[32];
        std::snprintf(col, sizeof col, " %17s", outcome_name(o).c_str());
        out += col;
    }
    out += "  runs/diag  wall s/diag\n";
    for (const auto& [hidden, row] : rows) {
        char line[64];
        std::snprintf(line, sizeof line, "%-17s %3d", hidden.c_str(), row.experiments);
        out += line;
        for (PowerOutcome o : kPowerOutcomes) {
            const auto it = row.counts.find(o);
            std::snprintf(line, sizeof line, " %17d", it == row.counts.end() ? 0 : it->second);
            out += line;
        }
        const double n = row.experiments > 0 ? row.experiments : 1;
        std::snprintf(line, sizeof line, "  %9.1f  %11.0f\n", row.runs / n, row.wall_seconds / n);
        out += line;
    }
    return out;
}

}  // namespace granary::bench
