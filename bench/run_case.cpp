// Runs one case of a study with run_silo_case and prints the SiloResult as JSON, with wall
// seconds and particle-steps per second (whole run and discharge phase alone).
//
// usage: run_case STUDY.json [--case NAME [--replicate R] | --index K] [--threads N]
//                 [--set /json/pointer=value ...] [--print-case]
//                 [--checkpoint PATH] [--stop-at-discharge | --stop-after-discharge-s S]
//                 [--out FILE] [--no-series]
//
//   --set P=V            change the study file before it is parsed (V is JSON, else a string),
//                        e.g. --set /run/scale=0.2 --set /particles/fill_mass_kg=0.5
//   --print-case         print the expanded case (case_to_json) and exit
//   --checkpoint PATH    resume from PATH if it exists; write it there when stopped
//   --stop-at-discharge  run fill and settle, checkpoint the settled bed at the moment the
//                        stopper is removed (needs --checkpoint) and exit; a later run with the
//                        same --checkpoint times the discharge only
//   --stop-after-discharge-s S  run on until S simulated seconds after the stopper went,
//                        checkpoint the flowing bed there (needs --checkpoint) and exit; a later
//                        run with the same --checkpoint times steady flow, past the start-up
//   --out FILE           write the JSON there instead of stdout
//   --no-series          drop result.series from the printed JSON (smaller output)
//
// Output: {"case": ..., "result": result_to_json(...), "wall_seconds", "steps",
//          "particle_steps", "particle_steps_per_s", "discharge": {"wall_seconds", "steps",
//          "particle_steps", "particle_steps_per_s", "particles_at_start",
//          "particles_simulated_at_start"}, "phases": [{"phase", "wall_seconds", "cpu_seconds",
//          "steps", "simulated_s", "particle_steps", "particles_at_end"}, ...]} (at start: the
//          first progress report of the discharge; simulated: with the grains that are below the
//          outlet but not yet removed).
// Particle-steps are summed over the run: particles present x steps, between progress
// reports (every chunk of at most 1000 steps). "phases" splits the run into fill, settle and
// discharge, in the order run: a chunk belongs to the phase the run was in when it began (a
// report names the phase after its chunk), the wall and CPU time before the first report to
// the first phase; its particle-steps count the particles in the system (those below the
// outlet included), the mean of the counts at the chunk's start and end, as
// bench/liggghts/whole_run.py counts LIGGGHTS's.
#include <atomic>
#include <chrono>
#include <ctime>
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "silo/case_json.hpp"
#include "silo/result_json.hpp"
#include "silo/silo_run.hpp"
#include "silo/study.hpp"
#include "command_line.hpp"
#include "study_loading.hpp"

using namespace granary::silo;
using Clock = std::chrono::steady_clock;

namespace {

[[noreturn]] void usage(const std::string& why) {
    std::exit(granary::cli::report_usage_error(granary::cli::UsageError(why), "run_case"));
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// CPU seconds of the whole process (all threads): with wall seconds, shows a starved phase.
double process_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// One phase of the run as the progress reports see it (see the header).
struct PhaseTally {
    std::string phase;
    double wall_seconds = 0.0, cpu_seconds = 0.0, steps = 0.0, simulated_s = 0.0, particle_steps = 0.0;
    long long particles_at_end = 0;
};

}  // namespace

int main(int argc, char** argv) {
    std::string study_path, case_name, checkpoint, out_path;
    int index = -1, replicate = -1, threads = 0;
    bool print_case = false, stop_at_discharge = false, no_series = false;
    double stop_after_discharge_s = -1.0;  // < 0: not asked
    std::vector<std::string> sets;
    CLI::App app("Runs one case of a study and prints its result as JSON, with wall seconds and throughput.");
    granary::cli::apply_conventions(app, "run_case");
    app.add_option("STUDY", study_path, "the study file")->required()->type_name("");
    auto* name = app.add_option("--case", case_name, "the case by name")->type_name("NAME");
    granary::cli::add_integer(app, "--replicate", replicate, 0, std::numeric_limits<int>::max(),
                              "its replicate (default: the first)", "R")
        ->needs(name);
    granary::cli::add_integer(app, "--index", index, 0, std::numeric_limits<int>::max(),
                              "the case by index (default: the first)", "K")
        ->excludes(name);
    granary::cli::add_integer(app, "--threads", threads, 1, 1024, "threads (default: the study's)");
    granary::bench::add_set_option(app, sets);
    app.add_flag("--print-case", print_case, "print the expanded case and exit");
    auto* checkpoint_option =
        app.add_option("--checkpoint", checkpoint, "resume from PATH if it exists; write it there when stopped")
            ->type_name("PATH");
    auto* at_discharge = app.add_flag("--stop-at-discharge", stop_at_discharge,
                                      "checkpoint the settled bed when the stopper goes, and exit")
                             ->needs(checkpoint_option);
    granary::cli::add_number(app, "--stop-after-discharge-s", stop_after_discharge_s, 0.0, 1e6,
                             "checkpoint the flowing bed S simulated seconds after the stopper went, and exit")
        ->needs(checkpoint_option)
        ->excludes(at_discharge);
    app.add_option("--out", out_path, "write the JSON here instead of stdout")->type_name("FILE");
    app.add_flag("--no-series", no_series, "drop result.series from the JSON");
    if (auto code = granary::cli::parse_main(app, argc, argv)) return *code;

    SiloCase c;
    try {
        const Study st = granary::bench::load_study(study_path, sets);
        c = granary::bench::pick_case(st, case_name, replicate, index);
    } catch (const StudyError& e) {
        std::cerr << "run_case: study: " << e.what() << "\n";
        return 1;
    } catch (const std::invalid_argument& e) {
        usage(e.what());
    }
    if (threads > 0) c.run.threads = threads;

    std::ofstream file_out;
    if (!out_path.empty()) {
        file_out.open(out_path);
        if (!file_out) usage("cannot write " + out_path);
    }
    std::ostream& out = out_path.empty() ? std::cout : file_out;

    if (print_case) {
        out << case_to_json(c).dump(2) << "\n";
        return 0;
    }

    // Progress hook: called after every chunk (progress_every_s = 0). Sums particle-steps and
    // marks the wall time at which the discharge phase starts.
    const double dt = c.run.time_step_s;
    std::atomic<bool> stop{false};
    double particle_steps = 0.0, discharge_particle_steps = 0.0;
    double last_sim_t = -1.0;
    long long last_inside = 0;
    bool in_discharge = false;
    Clock::time_point discharge_wall_start{}, discharge_wall_end{};
    double discharge_sim_start = 0.0, discharge_sim_end = 0.0;
    long long discharge_particles_start = 0, discharge_simulated_start = 0;
    std::string last_phase;
    std::vector<PhaseTally> phases;
    double tally_wall = 0.0, tally_cpu = process_cpu_seconds(), tally_sim_t = -1.0;
    long long tally_particles = 0;   // in the system at the previous report (0: an empty silo)

    RunHooks hooks;
    hooks.progress_every_s = 0.0;
    hooks.checkpoint_path = checkpoint;
    hooks.checkpoint_every_s = 1e12;  // only when stopped
    hooks.stop_requested = &stop;
    const auto start = Clock::now();
    hooks.on_progress = [&](const RunProgress& p) {
        {
            // The chunk just reported ran in the phase of the previous report.
            const std::string& phase = last_phase.empty() ? p.phase : last_phase;
            if (phases.empty() || phases.back().phase != phase) phases.push_back({phase});
            PhaseTally& t = phases.back();
            const double wall_now = seconds_since(start), cpu_now = process_cpu_seconds();
            const double sim_start = tally_sim_t >= 0.0 ? tally_sim_t : 0.0;
            const double steps = std::round((p.simulated_time_s - sim_start) / dt);
            t.wall_seconds += wall_now - tally_wall;
            t.cpu_seconds += cpu_now - tally_cpu;
            t.steps += steps;
            t.simulated_s += p.simulated_time_s - sim_start;
            t.particle_steps += steps * 0.5 * static_cast<double>(tally_particles + p.particles_simulated);
            t.particles_at_end = p.particles_simulated;
            tally_wall = wall_now;
            tally_cpu = cpu_now;
            tally_sim_t = p.simulated_time_s;
            tally_particles = p.particles_simulated;
        }
        if (last_sim_t >= 0.0) {
            const double steps = std::round((p.simulated_time_s - last_sim_t) / dt);
            // particles present during the chunk: the count at its start (insertion happens at
            // the start of a fill chunk, outflow during a discharge chunk; both are small).
            const double ps = steps * static_cast<double>(p.phase == "fill" ? p.particles_inside : last_inside);
            particle_steps += ps;
            if (in_discharge) discharge_particle_steps += ps;
        }
        if ((p.phase == "discharge" || p.phase == "done") && !in_discharge) {
            in_discharge = true;
            discharge_wall_start = Clock::now();
            discharge_sim_start = p.simulated_time_s;
            discharge_particles_start = p.particles_inside;
            discharge_simulated_start = p.particles_simulated;
            if (stop_at_discharge) stop = true;
        }
        // (Half a step of slack: the discharge time is a sum of steps.)
        if (p.phase == "discharge" && stop_after_discharge_s >= 0.0 && p.discharge_time_s >= stop_after_discharge_s - 0.5 * dt)
            stop = true;
        if (in_discharge) {
            discharge_sim_end = p.simulated_time_s;
            discharge_wall_end = Clock::now();
        }
        last_sim_t = p.simulated_time_s;
        last_inside = p.particles_inside;
        if (p.phase != last_phase) {
            std::cerr << "run_case: phase " << p.phase << " at t = " << p.simulated_time_s << " s, "
                      << p.particles_inside << " particles, wall " << seconds_since(start) << " s\n";
            last_phase = p.phase;
        }
    };

    nlohmann::json j;
    j["case"] = case_to_json(c);
    SiloResult r;
    try {
        r = run_silo_case(c, hooks);
    } catch (const RunInterrupted&) {
        const double wall = seconds_since(start);
        j["stopped_at_discharge"] = stop_at_discharge;
        if (stop_after_discharge_s >= 0.0) j["stopped_after_discharge_s"] = stop_after_discharge_s;
        j["checkpoint"] = checkpoint;
        j["wall_seconds"] = wall;
        j["simulated_time_s"] = last_sim_t;  // where the checkpoint was taken
        j["particles"] = last_inside;
        j["particle_steps"] = particle_steps;
        j["particle_steps_per_s"] = particle_steps / wall;
        out << j.dump(2) << "\n";
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "run_case: run failed: " << e.what() << "\n";
        return 1;
    }
    const double wall = seconds_since(start);
    const double discharge_wall =
        in_discharge ? std::chrono::duration<double>(discharge_wall_end - discharge_wall_start).count() : 0.0;
    nlohmann::json res = result_to_json(r);
    if (no_series) res.erase("series");
    j["result"] = res;
    j["wall_seconds"] = wall;
    j["steps"] = r.steps;
    j["particle_steps"] = particle_steps;
    j["particle_steps_per_s"] = particle_steps / wall;
    const double dsteps = std::round((discharge_sim_end - discharge_sim_start) / dt);
    j["discharge"] = {{"wall_seconds", discharge_wall},
                      {"steps", dsteps},
                      {"simulated_s", discharge_sim_end - discharge_sim_start},
                      {"particles_at_start", discharge_particles_start},
                      {"particles_simulated_at_start", discharge_simulated_start},
                      {"particle_steps", discharge_particle_steps},
                      {"particle_steps_per_s", discharge_wall > 0 ? discharge_particle_steps / discharge_wall : 0.0},
                      {"start_particle_steps_per_s",
                       discharge_wall > 0 ? dsteps * static_cast<double>(discharge_particles_start) / discharge_wall : 0.0}};
    j["phases"] = nlohmann::json::array();
    for (const PhaseTally& t : phases)
        j["phases"].push_back({{"phase", t.phase},
                               {"wall_seconds", t.wall_seconds},
                               {"cpu_seconds", t.cpu_seconds},
                               {"steps", t.steps},
                               {"simulated_s", t.simulated_s},
                               {"particle_steps", t.particle_steps},
                               {"particles_at_end", t.particles_at_end}});
    out << j.dump(2) << "\n";
    return 0;
}
