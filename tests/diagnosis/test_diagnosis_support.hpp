#pragma once
// Shared by the diagnosis tests: the tiny silo the twin experiments run, "measured" data made
// from simulation results, and a synthetic stand-in for the engine (fast tests of the logic).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "analysis/measured_data.hpp"
#include "diagnosis/options.hpp"
#include "diagnosis/report.hpp"
#include "silo/silo_case.hpp"
#include "silo/silo_result.hpp"

namespace granary::diagnosis::test {

using namespace silo;

// A silo shrunk to a few seconds of CPU per run: 45 mm bin, 35° hopper, 16 mm outlet (6.4 coarse
// diameters: at 5.6 temporary arches made the flow rate heavy-tailed), 3 g of 2.5 mm coarse and
// 1 mm fines (DR 2.5), about 700-1100 particles at 10-20 % fines; the bed sits in the hopper.
// Softer grains (E = 5 MPa, the engine's lower bound) allow a 2e-5 s step (45 % of the fines'
// Rayleigh time). The fill is one stream from a cylinder covering most of the bin; batch_count = 1
// is what the lab_filling candidate (and the hidden filling effect) use: one pour.
inline SiloCase tiny_case(const std::string& name, double fines_fraction) {
    SiloCase c;
    c.name = name;
    c.diameter_ratio = 2.5;
    c.fines_fraction = fines_fraction;
    c.fill_mass_kg = 0.003;
    c.geometry.bin_diameter_m = 0.045;
    c.geometry.bin_height_m = 0.08;
    c.geometry.hopper_angle_deg = 35.0;
    c.geometry.outlet_diameter_m = 0.016;
    MaterialSpec soft;
    soft.youngs_modulus_pa = 5e6;
    c.contact.wall_material = soft;
    SpeciesSpec coarse{.name = "coarse"};
    coarse.diameter_m = 0.0025;
    coarse.mass_fraction = 1.0 - fines_fraction;
    coarse.material = soft;
    SpeciesSpec fines{.name = "fines"};
    fines.diameter_m = 0.0025 / 2.5;
    fines.mass_fraction = fines_fraction;
    fines.material = soft;
    c.species = {coarse, fines};
    c.filling.region_radius_m = 0.018;
    c.filling.region_z_min_m = 0.024;
    c.filling.region_z_max_m = 0.08;
    c.filling.batch_count = 1;
    c.run.time_step_s = 2e-5;
    c.run.max_fill_time_s = 1.0;
    c.run.max_settle_time_s = 0.3;
    c.run.max_discharge_time_s = 1.0;
    c.run.jam_time_s = 0.3;
    c.run.segregation_samples = 10;
    c.run.threads = 1;
    c.run.force_lanes = 1;
    return c;
}

// The two mixtures of the synthetic-engine tests: 20 % and 40 % fines.
inline std::vector<SiloCase> two_cases() { return {tiny_case("f0.20", 0.2), tiny_case("f0.40", 0.4)}; }

// The lab's view of some runs of each case (results matched to cases by name): every trolley
// sample of every run, merged in order of M/M0, as fines_ratio rows (a sample that ties an earlier
// x, such as each run's last at M/M0 = 1, moves up by 1e-9), and one flow_rate row per run, as
// the lab repeats its discharges. Each row is then one run's measurement.
inline analysis::MeasuredDataset measured_from_runs(const std::vector<SiloCase>& cases,
                                                    const std::vector<SiloResult>& results) {
    analysis::MeasuredDataset d;
    for (const SiloCase& c : cases) {
        analysis::MeasuredCase m;
        m.mixture = c.name;
        m.dr = c.diameter_ratio;
        m.fines_fraction = c.fines_fraction;
        std::vector<std::pair<double, double>> samples;
        analysis::MeasuredSeries fl;
        for (const SiloResult& r : results) {
            if (r.case_name != c.name) continue;
            for (const SegregationSample& s : r.segregation)
                samples.push_back({std::min(s.cumulative_mass_ratio, 1.0), s.fines_ratio});
            if (r.flow.valid) {
                fl.x.push_back(0.0);
                fl.y.push_back(r.flow.rate_kg_s);
            }
        }
        std::sort(samples.begin(), samples.end());
        analysis::MeasuredSeries fr;
        for (const auto& [x, y] : samples) {
            fr.x.push_back(fr.x.empty() || x > fr.x.back() ? x : fr.x.back() + 1e-9);
            fr.y.push_back(y);
        }
        if (!fr.x.empty()) m.series[analysis::Quantity::FinesRatio] = fr;
        if (!fl.y.empty()) m.series[analysis::Quantity::FlowRate] = fl;
        d.cases.push_back(std::move(m));
    }
    return d;
}

// ---- a synthetic engine: each candidate leaves its own signature, plus seed noise ----
//   hopper sliding h, rolling factor f:  flow x (1 - 0.6 (h - 0.4)) (1 - 0.08 (f - 1)); final rise + 1.2 (h - 0.4)
//   batch filling, pour fraction p:      early + 1.2 (0.9 - p) (1 - x)^3, late - 0.8 (0.9 - p) x^6
//   size spread w:                       middle - 3 w sin(pi x)
//   pair rolling r:                      flow x (1 - 0.05 (r - 0.7)); early - 0.4 (r - 0.7) (1 - x)^4
//   aspect ratios a_c, a_f (shape):      flow x (1 - 0.1 (a_c - 1)); middle + 0.6 (a_c - 1) sin(2 pi x) - 0.5 (a_f - 1) x^4
//   bin height > 0.1 m (no candidate):   + 0.5 sin(6 pi x)
struct SyntheticEngine {
    double flow_noise = 0.04;     // relative, one run
    double curve_noise = 0.08;    // absolute, per trolley sample
    SiloResult operator()(const SiloCase& c) const {
        std::mt19937_64 rng(c.run.seed * 1000003ULL + std::hash<std::string>{}(c.name));
        std::normal_distribution<double> n01(0.0, 1.0);
        const double h = c.contact.coarse_hopper.sliding_friction;
        const double f = c.contact.coarse_hopper.rolling_friction / 0.6;
        const bool batches = c.filling.protocol == FillingProtocol::batches;
        const double p = c.filling.region_radius_m / (0.5 * c.geometry.bin_diameter_m);
        const SpeciesSpec& coarse = c.species[0];
        const double w = coarse.distribution == SizeDistribution::uniform_diameter
                             ? (coarse.diameter_max_m - coarse.diameter_min_m) / (coarse.diameter_max_m + coarse.diameter_min_m)
                             : 0.0;
        const double r = c.contact.coarse_fines.rolling_friction;
        const double a_c = c.species[0].aspect_ratio, a_f = c.species.size() > 1 ? c.species[1].aspect_ratio : 1.0;
        SiloResult out;
        out.case_name = c.name;
        out.replicate = c.replicate;
        out.flow.valid = true;
        out.flow.rate_kg_s = 0.017 * (1 - 0.6 * (h - 0.4)) * (1 - 0.08 * (f - 1)) * (1 - 0.05 * (r - 0.7)) *
                             (1 - c.fines_fraction * 0.2) * (1 - 0.1 * (a_c - 1)) * (1 + flow_noise * n01(rng));
        out.porosity = std::nan("");
        const int n = 10;
        const double phase = 0.02 * n01(rng);
        for (int k = 0; k < n; ++k) {
            const double x = (k + 1.0) / n - 0.01 + phase * (k + 1 < n ? 1 : 0);
            double y = 1 + 0.5 * std::exp(-x / 0.1) - 0.25 * std::sin(M_PI * x) + 0.4 * std::pow(x, 8);
            y += 1.2 * (h - 0.4) * std::pow(x, 8);
            if (batches) y += 1.2 * (0.9 - p) * std::pow(1 - x, 3) - 0.8 * (0.9 - p) * std::pow(x, 6);
            y -= 3 * w * std::sin(M_PI * x);
            y -= 0.4 * (r - 0.7) * std::pow(1 - x, 4);
            y += 0.6 * (a_c - 1) * std::sin(2 * M_PI * x) - 0.5 * (a_f - 1) * std::pow(x, 4);
            if (c.geometry.bin_height_m > 0.1) y += 0.5 * std::sin(6 * M_PI * x);
            y *= 1 + (1 - c.fines_fraction);   // stronger segregation at low fines fractions
            y = y / 2 + 0.5;
            y += curve_noise * n01(rng);
            SegregationSample s;
            s.cumulative_mass_ratio = std::min(x, 1.0);
            s.fines_ratio = std::max(y, 0.0);
            out.segregation.push_back(s);
        }
        return out;
    }
    DiagnosisRunner runner() const {
        return [engine = *this](const std::vector<SiloCase>& cases) {
            std::vector<SiloResult> out;
            for (const SiloCase& c : cases) out.push_back(engine(c));
            return out;
        };
    }
};

inline double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// "Measured" data: one run of each case of `truth` by `runner`, with a seed the diagnosis does
// not use.
inline analysis::MeasuredDataset measured_one_run_each(const std::vector<SiloCase>& truth, const DiagnosisRunner& runner,
                                                       std::uint64_t seed = 900) {
    std::vector<SiloCase> cases = truth;
    for (SiloCase& c : cases) c.run.seed = seed;
    return measured_from_runs(truth, runner(cases));
}

// ---- twin experiments on the real engine ----

// The two mixtures the twin tests use: f0.10 trains, f0.20 is held out (low fines fractions
// segregate most; about 700 and 1100 particles).
inline std::vector<SiloCase> twin_cases() { return {tiny_case("f0.10", 0.1), tiny_case("f0.20", 0.2)}; }

// GRANARY_TWIN_SEED_BASE (default 0) shifts every seed of a twin experiment, the "measured"
// runs' and the diagnosis's, so that the twin tests can be run on another draw.
inline std::uint64_t twin_seed_base() {
    const char* b = std::getenv("GRANARY_TWIN_SEED_BASE");
    return b ? std::strtoull(b, nullptr, 10) : 0;
}

struct TwinOutcome {
    DiagnosisReport report;
    double measured_seconds = 0.0, diagnosis_seconds = 0.0;
};

// "Measured" data: three runs per mixture of the engine with `hidden` switched on (set on the
// case fields directly, not through the candidate code), seeds 101-103 (the diagnosis uses 1-4;
// both shifted by twin_seed_base()):
// the seed-to-seed scatter of a run is the sampling noise, as in a lab experiment repeated three
// times. Then the diagnosis of the baseline model with `options`, two runs at a time,
// one thread each. Progress and the text report go to stdout.
inline TwinOutcome run_twin_experiment(const std::function<void(SiloCase&)>& hidden, int measured_runs = 3,
                                       const std::vector<SiloCase>& base = twin_cases(),
                                       const DiagnosisOptions& options_given = {}) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<SiloCase> truth;
    for (const SiloCase& b : base)
        for (int k = 0; k < measured_runs; ++k) {
            SiloCase c = b;
            hidden(c);
            c.run.seed = 101 + static_cast<std::uint64_t>(k) + twin_seed_base();
            truth.push_back(c);
        }
    const DiagnosisRunner runner = make_local_runner(2, 1);
    const analysis::MeasuredDataset measured = measured_from_runs(base, runner(truth));
    TwinOutcome out;
    out.measured_seconds = seconds_since(t0);
    std::printf("measured data: %d runs in %.0f s\n", static_cast<int>(truth.size()), out.measured_seconds);
    const auto t1 = std::chrono::steady_clock::now();
    DiagnosisOptions options = options_given;
    options.seed += twin_seed_base();
    out.report = diagnose(base, measured, options, runner, [&](const DiagnosisProgress& p) {
        std::printf("[%6.1f s] %-8s %2d/%2d runs  %s\n", seconds_since(t1), p.stage.c_str(), p.runs_done, p.runs_planned,
                    p.message.c_str());
        std::fflush(stdout);
    });
    out.diagnosis_seconds = seconds_since(t1);
    std::printf("%s\nmeasured data %.0f s, diagnosis %.0f s (%d runs), total %.0f s\n", to_text(out.report).c_str(),
                out.measured_seconds, out.diagnosis_seconds, out.report.runs, seconds_since(t0));
    return out;
}

inline const CandidateResult& find_result(const DiagnosisReport& r, const std::string& name) {
    for (const CandidateResult& c : r.candidates)
        if (c.name == name) return c;
    throw std::runtime_error("no candidate " + name + " in the report");
}

}  // namespace granary::diagnosis::test
