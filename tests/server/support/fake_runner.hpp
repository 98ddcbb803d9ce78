#pragma once
// A deterministic stand-in for silo::run_silo_case, for queue and worker tests that must not
// wait on the physics. It "simulates" a fixed number of steps of a seeded generator, honours
// RunHooks exactly as the engine does (progress, checkpoint file, resume, stop flag ->
// RunInterrupted) and returns a result that depends only on the case, so an interrupted and
// resumed run must equal an uninterrupted one.
//   case name contains "bad":   throws StudyError (deterministic failure)
//   case name contains "flaky": throws std::runtime_error every time (transient failure)
//   case name contains "jam":   the result is jammed
// The result is plausible enough for a diagnosis (a segregation curve with a final rise and a
// small seed-dependent scatter, a discharge series, flow rate and porosity).
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <unistd.h>

#include "silo/silo_run.hpp"
#include "silo/study.hpp"

namespace granary::testing {

struct FakeRunnerOptions {
    int steps = 20;
    double step_s = 0.005;     // wall seconds per step
    std::string log_path;      // if set, one line per run: "<case> <replicate> <first step> <pid>"
};

class FakeRunner {
public:
    explicit FakeRunner(FakeRunnerOptions options = {}) : options_(std::move(options)) {}

    silo::SiloResult operator()(const silo::SiloCase& c, const silo::RunHooks& hooks) const {
        if (c.name.find("bad") != std::string::npos) throw silo::StudyError("/name", "fake: this case is bad");
        if (c.name.find("flaky") != std::string::npos) throw std::runtime_error("fake: transient trouble");

        int step = 0;
        std::uint64_t state = c.run.seed * 6364136223846793005ULL + 1442695040888963407ULL;
        if (!hooks.checkpoint_path.empty() && std::filesystem::exists(hooks.checkpoint_path)) {
            std::ifstream in(hooks.checkpoint_path);
            in >> step >> state;
            if (!in) throw std::runtime_error("fake: unreadable checkpoint " + hooks.checkpoint_path);
        }
        log_start(c, step);
        auto last_checkpoint = std::chrono::steady_clock::now();
        for (; step < options_.steps; ++step) {
            if (hooks.stop_requested && hooks.stop_requested->load()) {
                write_checkpoint(hooks.checkpoint_path, step, state);
                throw silo::RunInterrupted();
            }
            std::this_thread::sleep_for(std::chrono::duration<double>(options_.step_s));
            state = state * 6364136223846793005ULL + 1442695040888963407ULL;
            if (hooks.on_progress) {
                silo::RunProgress p;
                p.phase = step < options_.steps / 2 ? "fill" : "discharge";
                p.fraction_done = double(step + 1) / options_.steps;
                p.simulated_time_s = 0.01 * (step + 1);
                p.particles_inside = options_.steps - step;
                p.eta_s = options_.step_s * (options_.steps - step - 1);
                hooks.on_progress(p);
            }
            auto now = std::chrono::steady_clock::now();
            if (std::chrono::duration<double>(now - last_checkpoint).count() >= hooks.checkpoint_every_s) {
                write_checkpoint(hooks.checkpoint_path, step + 1, state);
                last_checkpoint = now;
            }
        }
        return result_for(c, state);
    }

    static silo::SiloResult result_for(const silo::SiloCase& c, std::uint64_t state) {
        silo::SiloResult r;
        r.case_name = c.name;
        r.replicate = c.replicate;
        r.fill = {{"coarse", 1.0, 1.0, 100}, {"fines", 0.5, 0.5, 400}};
        r.particle_count = static_cast<long long>(state % 100000);
        r.jammed = c.name.find("jam") != std::string::npos;
        r.porosity = 0.40 + 0.01 * c.fines_fraction + 0.001 * static_cast<double>(c.run.seed % 5);
        r.bulk_density_kg_m3 = 1348.0 * (1 - r.porosity);
        r.flow.rate_kg_s = 0.1 + 0.01 * c.diameter_ratio - 0.02 * c.fines_fraction + 1e-3 * static_cast<double>(c.run.seed % 7);
        r.flow.valid = !r.jammed;
        r.flow.r_squared = 0.999;
        r.beverloo_kg_s = 0.11;
        r.arteaga_tuzun_limit = c.diameter_ratio > 0 ? 4.0 / (4.0 + c.diameter_ratio) : 0.0;
        for (int i = 0; i <= 10; ++i) {
            double t = 0.1 * i;
            r.series.push_back({t, {r.flow.rate_kg_s * t * 0.6, r.flow.rate_kg_s * t * 0.4},
                                {1.0 - r.flow.rate_kg_s * t * 0.6, 0.5 - r.flow.rate_kg_s * t * 0.4}, 500 - 40 * i});
        }
        // A plausible segregation curve for the diagnosis: fines first, then depleted, then a
        // final rise, with a little seed-dependent scatter (replicates differ, as real runs do).
        for (int i = 1; i <= 5; ++i) {
            const double noise = 0.01 * static_cast<double>((c.run.seed * 7 + i * 3) % 5) - 0.02;
            const double shape = i == 5 ? 1.15 : 1.0 + 0.1 * (3 - i);
            r.segregation.push_back({0.3, c.fines_fraction * (shape + noise), shape + noise, 0.2 * i});
        }
        r.steps = 1000;
        return r;
    }

private:
    static void write_checkpoint(const std::string& path, int step, std::uint64_t state) {
        if (path.empty()) return;
        {
            std::ofstream out(path + ".tmp");
            out << step << ' ' << state << '\n';
        }
        std::filesystem::rename(path + ".tmp", path);   // atomic: a kill never leaves half a file
    }

    void log_start(const silo::SiloCase& c, int step) const {
        if (options_.log_path.empty()) return;
        std::ofstream out(options_.log_path, std::ios::app);
        out << c.name << ' ' << c.replicate << ' ' << step << ' ' << getpid() << '\n';
    }

    FakeRunnerOptions options_;
};

}  // namespace granary::testing
