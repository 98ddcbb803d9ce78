// Which way each candidate model extension moves the baseline's flow rate and segregation curve:
// runs cases of a study with the baseline model (several seeds, for the noise) and with each
// available candidate of diagnosis/candidate_effects.hpp switched on at a stated value (one seed, the
// baseline's first), and prints per run the flow rate and the shape of phi_F/phi_F0 vs M/M0:
//   start  the first sample's ratio (the lab's curves start further from 1 than the thesis DEM's)
//   min    the lowest ratio and the M/M0 where it lies (middle retention)
//   rise   the M/M0 of the first sample after the minimum with a ratio >= 1 (the final rise)
//   end    the last sample's ratio (how high the final rise goes)
// The README's comparison with the thesis quotes this program's output.
//
// usage: extension_effects STUDY.json --cases A,C [--seeds N] [--jobs J] [--set /pointer=value ...]
//                          [--value candidate=v1[,v2]] [--models baseline,size_spread,...] [--out FILE.json]
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/field_table.hpp"
#include "diagnosis/candidate_effects.hpp"
#include "silo/local_runner.hpp"
#include "silo/study.hpp"
#include "command_line.hpp"
#include "study_loading.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;

namespace {

[[noreturn]] void usage(const std::string& why) {
    std::exit(granary::cli::report_usage_error(granary::cli::UsageError(why), "extension_effects"));
}

// Values inside each candidate's physical range, clearly away from the baseline: what a lab with
// the effect would plausibly have (override with --value).
std::map<std::string, std::vector<double>> default_values() {
    return {{"size_spread", {0.15}},          // +-15 % of the diameter within each sieve cut
            {"lab_filling", {0.2}},           // pour region 0.2 x the bin radius
            {"hopper_roughness", {0.8, 2.0}}, // hopper sliding friction 0.8, rolling friction x 2
            {"pair_rolling", {1.5}},          // fines-coarse rolling friction coefficient 1.5
            {"particle_shape", {2.0, 1.5}}};  // rows of three: coarse twice as long as wide, fines 1.5
}

struct CurveShape {
    double flow_kg_s = std::nan("");
    double start = std::nan(""), min = std::nan(""), min_at = std::nan(""), rise_at = std::nan(""),
           end = std::nan("");
};

CurveShape shape_of(const SiloResult& r) {
    CurveShape s;
    if (r.flow.valid) s.flow_kg_s = r.flow.rate_kg_s;
    const auto& g = r.segregation;
    if (g.empty()) return s;
    s.start = g.front().fines_ratio;
    s.end = g.back().fines_ratio;
    std::size_t k_min = 0;
    for (std::size_t k = 0; k < g.size(); ++k)
        if (g[k].fines_ratio < g[k_min].fines_ratio) k_min = k;
    s.min = g[k_min].fines_ratio;
    s.min_at = g[k_min].cumulative_mass_ratio;
    for (std::size_t k = k_min; k < g.size(); ++k)
        if (g[k].fines_ratio >= 1.0) {
            s.rise_at = g[k].cumulative_mass_ratio;
            break;
        }
    return s;
}

nlohmann::json to_json(const CurveShape& s) {
    auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
    return {{"flow_kg_s", num(s.flow_kg_s)}, {"start", num(s.start)}, {"min", num(s.min)},
            {"min_at", num(s.min_at)},       {"rise_at", num(s.rise_at)}, {"end", num(s.end)}};
}

struct Run {
    std::string case_name, model, values;
    SiloCase c;
};

}  // namespace

int main(int argc, char** argv) {
    std::string study_path, out_path;
    std::vector<std::string> case_names, sets, models;   // models: empty = the baseline and every candidate
    int seeds = 2, jobs = 2;
    std::map<std::string, std::vector<double>> values = default_values();
    std::string case_list, model_list;
    std::vector<std::string> value_settings;
    CLI::App app("Which way each candidate model extension moves the baseline's flow rate and segregation curve.");
    granary::cli::apply_conventions(app, "extension_effects");
    app.add_option("STUDY", study_path, "the study file")->required()->type_name("");
    app.add_option("--cases", case_list, "the cases to run, comma-separated")->required()->type_name("A,C");
    granary::cli::add_integer(app, "--seeds", seeds, 1, 10000, "baseline runs per case, seeds +0, +1, ...");
    granary::cli::add_integer(app, "--jobs", jobs, 1, 1024, "runs at a time");
    granary::bench::add_set_option(app, sets);
    app.add_option("--value", value_settings, "a candidate's parameter values")->type_name("CANDIDATE=V1[,V2]");
    app.add_option("--models", model_list, "baseline and candidates to run (default all)")->type_name("baseline,NAME");
    app.add_option("--out", out_path, "also write the rows as JSON here")->type_name("FILE.json");
    if (auto code = granary::cli::parse_main(app, argc, argv)) return *code;
    case_names = granary::cli::split_list(case_list, ',');
    if (!model_list.empty()) models = granary::cli::split_list(model_list, ',');
    for (const std::string& v : value_settings) {
        const auto eq = v.find('=');
        if (eq == std::string::npos) usage("--value wants candidate=v1[,v2], got " + v);
        std::vector<double> parsed;
        for (const std::string& x : granary::cli::split_list(v.substr(eq + 1), ',')) {
            char* end = nullptr;
            const double d = std::strtod(x.c_str(), &end);
            if (x.empty() || *end != '\0' || !std::isfinite(d)) usage("--value " + v.substr(0, eq) + ": '" + x + "' is not a number");
            parsed.push_back(d);
        }
        values[v.substr(0, eq)] = parsed;
    }
    if (study_path.empty() || case_names.empty()) usage("STUDY.json and --cases are needed");
    for (const auto& [name, v] : values) {
        const CandidateEffect* e = find_candidate(name);
        if (!e || !e->available) usage("--value: no available candidate named " + name);
        if (v.size() != e->parameters.size())
            usage("--value " + name + ": wants " + std::to_string(e->parameters.size()) + " value(s)");
    }
    for (const std::string& m : models)
        if (m != "baseline" && !find_candidate(m)) usage("--models: no candidate named " + m);

    std::vector<Run> runs;
    try {
        const Study st = granary::bench::load_study(study_path, sets);
        for (const std::string& name : case_names) {
            const SiloCase* base = &granary::bench::pick_case(st, name, 0);
            const auto wanted = [&](const std::string& model) {
                return models.empty() || std::find(models.begin(), models.end(), model) != models.end();
            };
            for (int r = 0; r < seeds && wanted("baseline"); ++r) {
                SiloCase c = *base;
                c.run.seed = base->run.seed + static_cast<std::uint64_t>(r);
                c.replicate = r;
                runs.push_back({name, "baseline", "seed +" + std::to_string(r), c});
            }
            for (const CandidateEffect& e : default_candidates()) {
                if (!e.available || !wanted(e.name)) continue;
                const auto v = values.find(e.name);
                if (v == values.end()) continue;
                std::string text;
                for (std::size_t k = 0; k < v->second.size(); ++k)
                    text += (k ? ", " : "") + e.parameters.at(k).name + " = " + granary::analysis::format_number(v->second[k]);
                runs.push_back({name, e.name, text, e.apply(*base, v->second)});
            }
        }
    } catch (const std::exception& e) {
        std::cerr << "extension_effects: " << e.what() << "\n";
        return 1;
    }

    std::vector<SiloCase> cases;
    for (const Run& r : runs) cases.push_back(r.c);
    std::fprintf(stderr, "extension_effects: %zu runs, %d at a time\n", cases.size(), jobs);
    const std::vector<SiloResult> results = make_local_runner(jobs, 1)(cases);

    nlohmann::json out = nlohmann::json::array();
    std::printf("%-6s %-18s %-52s %9s %6s %6s %6s %6s %6s %8s\n", "case", "model", "values", "W_kg_s", "start",
                "min", "min_at", "rise", "end", "particles");
    for (std::size_t k = 0; k < runs.size(); ++k) {
        const CurveShape s = shape_of(results[k]);
        std::printf("%-6s %-18s %-52s %9.4f %6.2f %6.2f %6.2f %6.2f %6.2f %8lld\n", runs[k].case_name.c_str(),
                    runs[k].model.c_str(), runs[k].values.c_str(), s.flow_kg_s, s.start, s.min, s.min_at, s.rise_at,
                    s.end, results[k].particle_count);
        for (const std::string& w : results[k].warnings) std::printf("       warning: %s\n", w.c_str());
        nlohmann::json row = to_json(s);
        row["case"] = runs[k].case_name;
        row["model"] = runs[k].model;
        row["values"] = runs[k].values;
        row["particles"] = results[k].particle_count;
        row["curve"] = nlohmann::json::array();
        for (const SegregationSample& g : results[k].segregation)
            row["curve"].push_back({g.cumulative_mass_ratio, g.fines_ratio});
        out.push_back(row);
    }
    if (!out_path.empty()) {
        std::ofstream f(out_path);
        f << out.dump(1) << "\n";
        if (!f) {
            std::cerr << "extension_effects: cannot write " << out_path << "\n";
            return 1;
        }
    }
    return 0;
}
