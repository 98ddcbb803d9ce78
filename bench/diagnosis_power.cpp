// The power of the diagnosis: for each candidate effect hidden at a physical value in twin
// "measured" data, and for the baseline itself (nothing hidden), K independent twin experiments,
// each with new seeds for the measured runs and for the model: one measured discharge per
// mixture (as most labs have), then the diagnosis of the baseline model. Prints the confusion
// matrix (bench/diagnosis_power_tally.hpp: right, wrong cause, cannot tell apart, unexplained,
// missed, false alarm) with the runs and wall time per diagnosis.
//
// The twin scale is the twin tests' (tests/diagnosis/test_diagnosis_support.hpp: two mixtures,
// about 700 and 1100 particles). Each experiment's result is appended as one JSON line to --out,
// so the table is built over several sittings: an experiment already in the file under the same
// configuration (options and measured runs) is skipped.
//
// --fill-factor F runs the experiments in the twin silo grown to F times its fill (bin and fill
// region x F^(1/3), the outlet kept, the time limits x F): F = 8 is about 5 600-8 800 particles.
// Each record has the measured runs' particle counts. The hidden effects and the grown twin
// are bench/hidden_effects.hpp's; bench/effect_size measures how large each effect is.
//
// usage: diagnosis_power [--experiments K] [--hidden baseline,hopper_roughness,a+b,...] [--jobs J]
//                        [--fill-factor F]
//                        [--options JSON] [--out FILE.jsonl] [--report-dir DIR] [--tally-only]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command_line.hpp"
#include "diagnosis/diagnosis.hpp"
#include "diagnosis/options.hpp"
#include "diagnosis/report.hpp"
#include "diagnosis_power_tally.hpp"
#include "hidden_effects.hpp"
#include "silo/local_runner.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using nlohmann::json;

namespace {

// Experiment k: the measured runs with seed 10001 + 100 k, the model's replicates with
// 1 + 100 k + r: no two experiments (and no measured and model run) share a seed.
std::uint64_t measured_seed(int k) { return 10001 + 100 * static_cast<std::uint64_t>(k); }
std::uint64_t model_seed(int k) { return 1 + 100 * static_cast<std::uint64_t>(k); }

json run_experiment(const std::string& hidden, int k, double fill_factor, const DiagnosisOptions& base_options,
                    const std::string& config, const BatchRunner& runner, const std::string& report_dir) {
    using granary::diagnosis::test::seconds_since;
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<SiloCase> cases = granary::bench::twin_cases_grown(fill_factor);
    std::vector<SiloCase> truth;
    for (SiloCase c : cases) {
        (*granary::bench::hidden_effect(hidden))(c);
        c.run.seed = measured_seed(k);
        truth.push_back(c);
    }
    const std::vector<SiloResult> truth_runs = runner(truth);
    const granary::analysis::MeasuredDataset measured = granary::diagnosis::test::measured_from_runs(cases, truth_runs);
    json particles = json::object();   // of each measured run, by mixture
    for (const SiloResult& t : truth_runs) particles[t.case_name] = t.particle_count;
    const double measured_seconds = seconds_since(t0);
    DiagnosisOptions options = base_options;
    options.seed = model_seed(k);
    const auto t1 = std::chrono::steady_clock::now();
    const DiagnosisReport r = diagnose(cases, measured, options, runner, [&](const DiagnosisProgress& p) {
        std::printf("  [%6.0f s] %-10s %2d/%2d runs, eta %s  %s\n", seconds_since(t1), p.stage.c_str(), p.runs_done,
                    p.runs_planned, std::isfinite(p.eta_seconds) ? (std::to_string(static_cast<int>(p.eta_seconds)) + " s").c_str() : "?",
                    p.message.c_str());
        std::fflush(stdout);
    });
    const json report = to_json(r);
    if (!report_dir.empty()) {
        const std::string path = report_dir + "/" + hidden + "_" + std::to_string(k) + ".txt";
        std::ofstream(path) << to_text(r);
    }
    return {{"hidden", hidden},
            {"experiment", k},
            {"config", config},
            {"measured_seed", measured_seed(k)},
            {"model_seed", model_seed(k)},
            {"verdict", verdict_name(r.verdict)},
            {"causes", r.causes},
            {"outcome", granary::bench::outcome_name(granary::bench::classify(hidden, verdict_name(r.verdict), r.causes))},
            {"runs", r.runs},
            {"wall_seconds", r.wall_seconds},
            {"measured_seconds", measured_seconds},
            {"measured_particles", particles},
            {"best_vs_second_z", report["best_vs_second_z"]},
            {"decisions", report["decisions"]},
            {"sequential_stop", r.sequential_stop},
            {"stages", report["stages"]},
            {"summary", r.summary}};
}

}  // namespace

int main(int argc, char** argv) {
    int experiments = 2;
    granary::bench::TwinBenchOptions o;
    o.hidden_list = "baseline,hopper_roughness,lab_filling";
    o.out_path = "bench/results/diagnosis_power.jsonl";
    // A lean start (two baseline replicates, one per probe) that the sequential design adds to
    // where a decision is close, within the issue's budget of 40 runs per diagnosis.
    std::string options_text = R"({"baseline_replicates": 2, "fit_replicates": 1, "run_budget": 40})";
    CLI::App app("The diagnosis's power: confusion matrix over independent twin experiments per hidden effect.");
    granary::cli::apply_conventions(app, "diagnosis_power");
    granary::cli::add_integer(app, "--experiments", experiments, 1, 1000, "twin experiments per hidden effect (K)");
    app.add_option("--options", options_text, "diagnosis options (JSON object, as POST .../diagnose takes)")->type_name("JSON");
    std::string report_dir;
    app.add_option("--report-dir", report_dir, "also write each diagnosis's text report there, as HIDDEN_K.txt")
        ->type_name("DIR")
        ->check(CLI::ExistingDirectory);
    granary::bench::add_twin_bench_options(app, o, "experiment");
    if (auto code = granary::cli::parse_main(app, argc, argv)) return *code;
    if (auto code = granary::bench::check_hidden(o, "diagnosis_power")) return *code;
    const std::vector<std::string>& hidden = o.hidden;
    const double fill_factor = o.fill_factor;
    const std::string& out_path = o.out_path;
    DiagnosisOptions options;
    try {
        options = options_from_json(json::parse(options_text));
    } catch (const json::exception& e) {
        return granary::cli::report_usage_error(granary::cli::UsageError(std::string("--options: not JSON: ") + e.what()),
                                                "diagnosis_power");
    } catch (const DiagnosisError& e) {
        return granary::cli::report_usage_error(granary::cli::UsageError("--options" + e.field + ": " + e.reason), "diagnosis_power");
    }
    // The configuration an experiment's result belongs to: the options as the report writes
    // them (seed aside: each experiment sets its own) and the measured data's make-up.
    json config_json = options_to_json(options);
    config_json.erase("seed");
    const std::string config = granary::bench::scale_name(fill_factor) + ", 1 measured run per mixture; options " + config_json.dump();

    std::vector<json> records = granary::bench::read_records(out_path);
    if (!o.tally_only) {
        std::set<std::pair<std::string, int>> done;
        for (const json& r : records)
            if (r.value("config", "") == config) done.insert({r.value("hidden", ""), r.value("experiment", -1)});
        const BatchRunner runner = make_local_runner(o.jobs, 1);
        for (int k = 0; k < experiments; ++k)
            for (const std::string& h : hidden) {
                if (done.count({h, k})) {
                    std::printf("%s #%d: in %s, skipped\n", h.c_str(), k, out_path.c_str());
                    continue;
                }
                std::printf("%s #%d: measured seed %llu, model seeds from %llu\n", h.c_str(), k,
                            static_cast<unsigned long long>(measured_seed(k)), static_cast<unsigned long long>(model_seed(k)));
                std::fflush(stdout);
                const json record = run_experiment(h, k, fill_factor, options, config, runner, report_dir);
                std::ofstream out(out_path, std::ios::app);
                out << record.dump() << "\n";
                if (!out) {
                    std::fprintf(stderr, "diagnosis_power: cannot append to %s\n", out_path.c_str());
                    return 1;
                }
                std::printf("%s #%d: %s%s, %d runs, %.0f s\n", h.c_str(), k, record["verdict"].get<std::string>().c_str(),
                            record["causes"].empty() ? "" : (" " + record["causes"].dump()).c_str(), record["runs"].get<int>(),
                            record["wall_seconds"].get<double>());
                std::fflush(stdout);
                records.push_back(record);
            }
    }
    std::printf("\n%s\n%s", config.c_str(), granary::bench::table_text(granary::bench::tally(records, config)).c_str());
    return 0;
}
