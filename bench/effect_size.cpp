// How large each hidden effect of bench/diagnosis_power is against the scatter of one measured
// discharge per mixture: the most any diagnosis can find at that scale.
//
// For each hidden effect, R runs of each twin mixture with the effect switched on (the
// "truth"), and R runs of the baseline model, shared by all effects; every run has its own seed.
// Each truth replicate in turn is the measured data (one discharge per mixture, as in
// diagnosis_power's experiments) and is compared with all R baseline runs as the diagnosis's
// first decision compares them (compare_with_measured at the default options): its z (the
// threshold is discrepancy_z, 2.33) and whether the discrepancy is significant. The diagnosis
// sees the same kind of data with at most as many baseline replicates (it starts from 2), so
// the share found significant here bounds its power from above; for the baseline (nothing
// hidden) it is the false-alarm rate of that decision. Also, per mixture and averaged over the
// truth replicates: the flow-rate shift of the truth from the baseline mean (relative, and as
// the decision's z) and the fines-ratio chi^2 per sample.
//
// Each hidden effect's result is one JSON line appended to --out (resumed: an effect already
// there under the same configuration is skipped).
//
// usage: effect_size [--replicates R] [--hidden baseline,hopper_roughness,...] [--fill-factor F]
//                    [--jobs J] [--out FILE.jsonl] [--tally-only]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command_line.hpp"
#include "diagnosis/comparison.hpp"
#include "diagnosis/options.hpp"
#include "hidden_effects.hpp"
#include "silo/local_runner.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using nlohmann::json;

namespace {

// Seeds apart from diagnosis_power's (measured 10001 + 100 k, model 1 + 100 k, k < 1000).
constexpr std::uint64_t kTruthSeed = 200001, kBaselineSeed = 300001;

std::vector<SiloCase> seeded(const std::vector<SiloCase>& cases, int replicates, std::uint64_t seed0,
                             const granary::bench::HiddenEffect& effect) {
    std::vector<SiloCase> out;
    for (int r = 0; r < replicates; ++r)
        for (SiloCase c : cases) {
            effect(c);
            c.run.seed = seed0 + static_cast<std::uint64_t>(r);
            c.replicate = r;
            out.push_back(c);
        }
    return out;
}

double median(std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double mean(const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

// The first decision's z for one measured replicate against some baseline runs, and whether
// the discrepancy is significant.
struct FirstDecision {
    double z;
    bool significant;
    ModelComparison comparison;
};
FirstDecision first_decision(const std::vector<SiloCase>& cases, const std::vector<SiloResult>& measured_runs,
                             const std::vector<SiloResult>& baseline) {
    const CompareOptions compare = DiagnosisOptions{}.compare;
    const auto measured = granary::diagnosis::test::measured_from_runs(cases, measured_runs);
    ModelComparison m = compare_with_measured(cases, baseline, measured, compare);
    const double n = m.effective_points;
    // As the diagnosis's baseline_discrepancy decision (sequential.cpp) puts it.
    const double z = m.chi_square_threshold > n ? compare.discrepancy_z * (m.chi_square - n) / (m.chi_square_threshold - n)
                                                : std::nan("");
    return {z, m.discrepancy_significant, std::move(m)};
}

// Replicate r's runs (one per case) of runs made replicate-major.
std::vector<SiloResult> replicate_of(const std::vector<SiloResult>& runs, std::size_t n_cases, std::size_t r) {
    return {runs.begin() + r * n_cases, runs.begin() + (r + 1) * n_cases};
}

// Each truth replicate as the measured data against all the baseline runs; then against fewer
// of them (Rb = 2, 3, 4, 6, 8, ... below R: for truth replicate t, the Rb replicates from t Rb
// on, cyclically), the power of the same decision with as many baseline replicates as a
// diagnosis may start from.
json effect_record(const std::string& hidden, const std::vector<SiloCase>& cases, const std::vector<SiloResult>& truth,
                   const std::vector<SiloResult>& baseline, int replicates, const std::string& config) {
    const std::size_t n_cases = cases.size(), R = static_cast<std::size_t>(replicates);
    std::vector<double> z;
    int significant = 0;
    std::map<std::string, std::vector<double>> flow_shift, flow_z, fines_chi2_per_point, particles;
    for (std::size_t r = 0; r < R; ++r) {
        const std::vector<SiloResult> one = replicate_of(truth, n_cases, r);
        for (const SiloResult& t : one) particles[t.case_name].push_back(static_cast<double>(t.particle_count));
        const FirstDecision d = first_decision(cases, one, baseline);
        z.push_back(d.z);
        significant += d.significant;
        for (const CaseComparison& c : d.comparison.cases) {
            if (c.flow_rate.present) {
                flow_shift[c.case_name].push_back(-c.flow_rate.relative_error * 100.0);   // truth vs baseline, %
                flow_z[c.case_name].push_back(-c.flow_rate.z);
            }
            if (c.fines_ratio && std::isfinite(c.fines_ratio->chi_square) && !c.fines_ratio->x.empty())
                fines_chi2_per_point[c.case_name].push_back(c.fines_ratio->chi_square / static_cast<double>(c.fines_ratio->x.size()));
        }
    }
    json with_fewer = json::array();
    for (std::size_t rb : {2, 3, 4, 6, 8, 12}) {
        if (rb >= R) break;
        std::vector<double> zb;
        int found = 0;
        for (std::size_t t = 0; t < R; ++t) {
            std::vector<SiloResult> some;
            for (std::size_t i = 0; i < rb; ++i) {
                const std::vector<SiloResult> b = replicate_of(baseline, n_cases, (t * rb + i) % R);
                some.insert(some.end(), b.begin(), b.end());
            }
            const FirstDecision d = first_decision(cases, replicate_of(truth, n_cases, t), some);
            zb.push_back(d.z);
            found += d.significant;
        }
        with_fewer.push_back({{"baseline_replicates", rb}, {"median_z", median(zb)}, {"significant", found}});
    }
    json per_case = json::object();
    for (const SiloCase& c : cases)
        per_case[c.name] = {{"particles", mean(particles[c.name])},
                            {"flow_shift_percent", mean(flow_shift[c.name])},
                            {"flow_z", mean(flow_z[c.name])},
                            {"fines_chi2_per_sample", mean(fines_chi2_per_point[c.name])}};
    return {{"hidden", hidden},
            {"config", config},
            {"replicates", replicates},
            {"truth_seeds_from", kTruthSeed},
            {"baseline_seeds_from", kBaselineSeed},
            {"decision_z", z},
            {"median_z", median(z)},
            {"significant", significant},
            {"with_fewer_baseline_runs", with_fewer},
            {"cases", per_case}};
}

// A number of a record; NaN where it was written as null (a NaN) or is missing.
double number(const json& j, const char* key) {
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::nan("");
}

void print_table(const std::vector<json>& records, const std::string& config) {
    std::printf("\n%s\n%-32s %3s %9s %12s  %s\n", config.c_str(), "hidden", "R", "median z", "significant",
                "per mixture: particles, flow shift % (z), fines chi2/sample");
    for (const json& r : records) {
        if (r.value("config", "") != config) continue;
        std::string cases;
        for (const auto& [name, c] : r["cases"].items()) {
            char text[160];
            std::snprintf(text, sizeof text, "  %s: %.0f, %+.1f %% (%+.1f), %.2f", name.c_str(), number(c, "particles"),
                          number(c, "flow_shift_percent"), number(c, "flow_z"), number(c, "fines_chi2_per_sample"));
            cases += text;
        }
        std::string fewer;
        for (const json& f : r.value("with_fewer_baseline_runs", json::array()))
            fewer += "  Rb " + std::to_string(f["baseline_replicates"].get<int>()) + ": " + std::to_string(f["significant"].get<int>());
        std::printf("%-32s %3d %9.2f %6d of %-3d%s\n%36s%s\n", r["hidden"].get<std::string>().c_str(), r["replicates"].get<int>(),
                    number(r, "median_z"), r["significant"].get<int>(), r["replicates"].get<int>(), cases.c_str(),
                    "significant with fewer baseline runs:", fewer.c_str());
    }
}

}  // namespace

int main(int argc, char** argv) {
    int replicates = 8;
    granary::bench::TwinBenchOptions o;
    o.hidden_list = "baseline,hopper_roughness,lab_filling,size_spread,pair_rolling";
    o.out_path = "bench/results/effect_size.jsonl";
    CLI::App app("How large each hidden effect is against the scatter of one measured discharge per mixture.");
    granary::cli::apply_conventions(app, "effect_size");
    granary::cli::add_integer(app, "--replicates", replicates, 2, 200, "truth runs per effect and baseline runs, per mixture (R)");
    granary::bench::add_twin_bench_options(app, o, "hidden effect");
    if (auto code = granary::cli::parse_main(app, argc, argv)) return *code;
    if (auto code = granary::bench::check_hidden(o, "effect_size")) return *code;
    const std::vector<std::string>& hidden = o.hidden;
    const double fill_factor = o.fill_factor;
    const std::string& out_path = o.out_path;
    const std::string config = granary::bench::scale_name(fill_factor) + ", 1 measured run per mixture against " +
                               std::to_string(replicates) + " baseline runs";
    std::vector<json> records = granary::bench::read_records(out_path);
    if (!o.tally_only) {
        const std::vector<SiloCase> cases = granary::bench::twin_cases_grown(fill_factor);
        const BatchRunner runner = make_local_runner(o.jobs, 1);
        std::vector<SiloResult> baseline;
        for (const std::string& h : hidden) {
            if (std::any_of(records.begin(), records.end(),
                            [&](const json& r) { return r.value("config", "") == config && r.value("hidden", "") == h; })) {
                std::printf("%s: in %s, skipped\n", h.c_str(), out_path.c_str());
                continue;
            }
            const auto t0 = std::chrono::steady_clock::now();
            if (baseline.empty())
                baseline = runner(seeded(cases, replicates, kBaselineSeed, *granary::bench::hidden_effect(granary::bench::kNothingHidden)));
            const std::vector<SiloResult> truth = runner(seeded(cases, replicates, kTruthSeed, *granary::bench::hidden_effect(h)));
            json record = effect_record(h, cases, truth, baseline, replicates, config);
            record["wall_seconds"] = granary::diagnosis::test::seconds_since(t0);
            std::ofstream out(out_path, std::ios::app);
            out << record.dump() << "\n";
            if (!out) {
                std::fprintf(stderr, "effect_size: cannot append to %s\n", out_path.c_str());
                return 1;
            }
            std::printf("%s: median z %.2f, %d of %d significant (%.0f s)\n", h.c_str(), number(record, "median_z"),
                        record["significant"].get<int>(), replicates, record["wall_seconds"].get<double>());
            std::fflush(stdout);
            records.push_back(record);
        }
    }
    print_table(records, config);
    return 0;
}
