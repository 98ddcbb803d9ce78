#pragma once
// The effects bench/diagnosis_power and bench/effect_size hide in twin "measured" data, set on
// the case fields directly (not through the candidate code), at the twin tests' values where
// they have one; and the twin mixtures those benches run, grown to a larger fill.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "../tests/diagnosis/test_diagnosis_support.hpp"
#include "command_line.hpp"
#include "diagnosis_power_tally.hpp"

namespace granary::bench {

using HiddenEffect = std::function<void(silo::SiloCase&)>;

inline const std::map<std::string, HiddenEffect>& hidden_effects() {
    using silo::SiloCase;
    static const std::map<std::string, HiddenEffect> effects = {
        {kNothingHidden, [](SiloCase&) {}},
        {"hopper_roughness",   // hopper sliding friction 0.85 (baseline 0.4), rolling friction x 1.8
         [](SiloCase& c) {
             c.contact.coarse_hopper.sliding_friction = c.contact.fines_hopper.sliding_friction = 0.85;
             c.contact.coarse_hopper.rolling_friction *= 1.8;
             c.contact.fines_hopper.rolling_friction *= 1.8;
         }},
        {"lab_filling",   // one pour through a region of 0.2 x the bin radius on the axis
         [](SiloCase& c) {
             c.filling.protocol = silo::FillingProtocol::batches;
             c.filling.region_radius_m = 0.2 * 0.5 * c.geometry.bin_diameter_m;
         }},
        {"size_spread",   // diameters uniform within +-15 % of each species' nominal one
         [](SiloCase& c) {
             for (silo::SpeciesSpec& s : c.species) {
                 s.distribution = silo::SizeDistribution::uniform_diameter;
                 s.diameter_min_m = 0.85 * s.diameter_m;
                 s.diameter_max_m = 1.15 * s.diameter_m;
             }
         }},
        {"pair_rolling",   // fines-coarse rolling friction coefficient 1.5
         [](SiloCase& c) { c.contact.coarse_fines.rolling_friction = 1.5; }},
    };
    return effects;
}

// A hidden name: one of hidden_effects(), or "a+b" of two of them, both switched on; nullopt
// when a name is unknown.
inline std::optional<HiddenEffect> hidden_effect(const std::string& name) {
    std::vector<HiddenEffect> parts;
    for (const std::string& e : hidden_effects_of(name)) {
        const auto it = hidden_effects().find(e);
        if (it == hidden_effects().end() || (e == kNothingHidden && name != e)) return std::nullopt;
        parts.push_back(it->second);
    }
    return [parts](silo::SiloCase& c) {
        for (const auto& f : parts) f(c);
    };
}

// The names hidden_effect() knows, for a usage error.
inline std::string known_hidden_effects() {
    std::string known;
    for (const auto& [name, f] : hidden_effects()) known += (known.empty() ? "" : ", ") + name;
    return known + ", or two of them as a+b";
}

// The twin mixtures (two, about 700 and 1 100 particles) grown to `factor` times their fill:
// bin and fill region x factor^(1/3), the outlet kept, the time limits x factor.
inline std::vector<silo::SiloCase> twin_cases_grown(double factor) {
    std::vector<silo::SiloCase> cases = diagnosis::test::twin_cases();
    const double f = std::cbrt(factor);
    for (silo::SiloCase& c : cases) {
        c.fill_mass_kg *= factor;
        c.geometry.bin_diameter_m *= f;
        c.geometry.bin_height_m *= f;
        c.filling.region_radius_m *= f;
        c.filling.region_z_min_m *= f;
        c.filling.region_z_max_m *= f;
        c.run.max_fill_time_s *= factor;
        c.run.max_discharge_time_s *= factor;
    }
    return cases;
}

// The scale a record was made at, as the records' "config" names it.
inline std::string scale_name(double fill_factor) {
    return fill_factor == 1.0 ? "twin scale" : "twin silo x " + nlohmann::json(fill_factor).dump() + " fill";
}

// The records of a results file, one JSON object a line; a line that is not JSON is left out,
// and said so on stderr.
inline std::vector<nlohmann::json> read_records(const std::string& path) {
    std::vector<nlohmann::json> out;
    std::ifstream in(path);
    int line_number = 0;
    for (std::string line; std::getline(in, line);) {
        ++line_number;
        if (line.empty()) continue;
        try {
            out.push_back(nlohmann::json::parse(line));
        } catch (const nlohmann::json::exception& e) {
            std::fprintf(stderr, "%s:%d: not a JSON line, left out (%s)\n", path.c_str(), line_number, e.what());
        }
    }
    return out;
}

// The command-line options both benches take, and the hidden effects named.
struct TwinBenchOptions {
    double fill_factor = 1.0;
    int jobs = 2;
    std::string hidden_list;
    std::string out_path;
    bool tally_only = false;
    std::vector<std::string> hidden;   // hidden_list, checked by check_hidden()
};

inline void add_twin_bench_options(CLI::App& app, TwinBenchOptions& o, const std::string& one_line_per) {
    cli::add_number(app, "--fill-factor", o.fill_factor, 1.0, 64.0, "the twin silo grown to this many times its fill");
    cli::add_integer(app, "--jobs", o.jobs, 1, 1024, "runs at a time");
    app.add_option("--hidden", o.hidden_list, "hidden effects, comma-separated; baseline: none")->type_name("baseline,NAME");
    app.add_option("--out", o.out_path, "results, one JSON line per " + one_line_per + " (appended; resumed)")->type_name("FILE.jsonl");
    app.add_flag("--tally-only", o.tally_only, "print the table of --out and run nothing");
}

// Splits --hidden into o.hidden; a usage error's exit code when a name is unknown.
inline std::optional<int> check_hidden(TwinBenchOptions& o, const std::string& program) {
    o.hidden = cli::split_list(o.hidden_list, ',');
    for (const std::string& h : o.hidden)
        if (!hidden_effect(h))
            return cli::report_usage_error(cli::UsageError("--hidden: unknown effect '" + h + "'; known: " + known_hidden_effects()),
                                           program);
    return std::nullopt;
}

}  // namespace granary::bench
