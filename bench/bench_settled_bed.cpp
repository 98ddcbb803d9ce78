// Engine throughput on a settled bed of the thesis material: 3.68 mm + 1.7 mm spheres,
// 30 % fines by mass, Test 15 coefficients, dt = 1e-5 s, in a box. Prints particle-steps per
// second for 1 and 2 threads (and 2 with the thread governor on, as silo runs use it), measured
// in the same run on the same settled state. With --kernel-lanes, each timing is repeated for
// each pair-kernel width (kernel_lanes.hpp) in turn, all from the same state, --repeats times
// over (interleaved: the load of a shared machine drifts), with medians and paired ratios.
//
//   bench_settled_bed [--particles N] [--steps S] [--fines-diameter D] [--thread-counts LIST]
//                     [--bed FILE] [--kernel-lanes W...] [--repeats R]
//
//   --thread-counts 1,2,3  time these fixed thread counts instead (each from the same settled
//                          state, in this order) and say whether their final states are
//                          bit-identical; one count alone is what a profiler is run on
//   --bed FILE             load the settled bed from FILE, or, when FILE does not exist, build it
//                          and save it there (a profile then sees the timed steps, not the fill)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "dem/insertion.hpp"
#include "dem/kernel_lanes.hpp"
#include "dem/system.hpp"

using namespace granary::dem;

namespace {

struct Options {
    long long particles = 20000;
    long long steps = 2000;
    double fines_diameter = 0.0017;
    std::vector<int> thread_counts;  // empty: 1, 2 and 2 governed
    std::string bed_path;
    std::vector<int> kernel_lanes;  // widths to time in turn (empty: the widest this CPU runs, once)
    long long repeats = 1;
};

// Exits with the help (0) or a usage error (2) when the command line asks for it.
Options parse(int argc, char** argv) {
    Options o;
    CLI::App app("Engine throughput (particle-steps per second) on a settled bed of the thesis material.");
    granary::cli::apply_conventions(app, "bench_settled_bed");
    // (At most 10 million: the bed's box grows with the count, and 1 KB each must fit in memory.)
    granary::cli::add_integer(app, "--particles", o.particles, 100, 10000000, "particles in the bed");
    granary::cli::add_integer(app, "--steps", o.steps, 1, 1000000000, "steps timed per thread count");
    granary::cli::add_number(app, "--fines-diameter", o.fines_diameter, 1e-5, 0.00368,
                             "fines diameter in m, at most the coarse one", "D_m");
    app.add_option("--thread-counts", o.thread_counts, "fixed thread counts to time, e.g. 1,2,3,4")
        ->delimiter(',')
        ->check(CLI::Range(1, 1024))
        ->type_name("LIST");
    app.add_option("--bed", o.bed_path, "load the settled bed from FILE; build and save it there if absent")
        ->type_name("FILE");
    app.add_option("--kernel-lanes", o.kernel_lanes,
                   "pair-kernel widths to time in turn (1, 4, 8; capped at the widest this CPU runs)")
        ->check(CLI::IsMember({1, 4, 8}));
    granary::cli::add_integer(app, "--repeats", o.repeats, 1, 1000, "rounds of all timings (with --kernel-lanes)");
    if (auto code = granary::cli::parse_main(app, argc, argv)) std::exit(*code);
    return o;
}

// The box of side `width` (walls and materials: what a checkpoint does not hold) and the species
// that fill it.
struct Box {
    std::vector<InsertionSpecies> species;
    double width = 0.0;
};

Box set_up_box(System& sys, const Options& o) {
    const Material pasta{2.5e7, 0.25, 1348.0};
    const int coarse = sys.materials.add_type("coarse", pasta);
    const int fines = sys.materials.add_type("fines", pasta);
    const int wall = sys.materials.add_type("wall", pasta);
    sys.materials.set_pair(coarse, coarse, {0.5, 0.4, 0.3});
    sys.materials.set_pair(coarse, fines, {0.5, 0.4, 0.7});
    sys.materials.set_pair(fines, fines, {0.5, 0.4, 0.7});
    sys.materials.set_pair(coarse, wall, {0.5, 0.4, 0.6});
    sys.materials.set_pair(fines, wall, {0.5, 0.4, 0.9});

    std::vector<InsertionSpecies> species(2);
    species[0] = {coarse, 1348.0, 0.00368, DiameterDistribution::single, 0, 0, 0.0};
    species[1] = {fines, 1348.0, o.fines_diameter, DiameterDistribution::single, 0, 0, 0.0};
    // Mass for the requested count at 30 % fines by mass.
    const std::vector<double> w = number_fractions({0.7, 0.3}, {species[0].mean_particle_mass(), species[1].mean_particle_mass()});
    const double mean_mass = w[0] * species[0].mean_particle_mass() + w[1] * species[1].mean_particle_mass();
    const double total = mean_mass * static_cast<double>(o.particles);
    species[0].target_mass_kg = 0.7 * total;
    species[1].target_mass_kg = 0.3 * total;

    const double volume = total / 1348.0 / 0.6;  // bed volume at ~0.6 solid fraction
    const double width = std::cbrt(volume / 1.0);
    sys.add_wall(std::make_unique<PlaneWall>(wall, "floor", Vec3(0, 0, 0), Vec3(0, 0, 1), false));
    sys.add_wall(std::make_unique<PlaneWall>(wall, "x0", Vec3(0, 0, 0), Vec3(1, 0, 0), false));
    sys.add_wall(std::make_unique<PlaneWall>(wall, "x1", Vec3(width, 0, 0), Vec3(-1, 0, 0), false));
    sys.add_wall(std::make_unique<PlaneWall>(wall, "y0", Vec3(0, 0, 0), Vec3(0, 1, 0), false));
    sys.add_wall(std::make_unique<PlaneWall>(wall, "y1", Vec3(0, width, 0), Vec3(0, -1, 0), false));
    return {species, width};
}

// The box filled by rain from above and settled.
void fill_and_settle(System& sys, const Box& box) {
    const std::vector<InsertionSpecies>& species = box.species;
    const double width = box.width;
    auto plan = plan_insertion(species, sys.rng());
    const double r = 0.5 * width;
    const RegionInserter inserter(CylinderRegion{r, r, r * 0.999, 0.0, 3.0 * width}, Vec3(0, 0, -0.5));
    while (!plan.empty()) {
        inserter.insert(sys, plan, 5000, species);
        sys.run(1000);
    }
    while (sys.kinetic_energy() / static_cast<double>(sys.particles.size()) > 1e-9 && sys.time() < 1.5) sys.run(1000);
}

// A saved bed starts with this line: a bed built with other options is refused, not timed.
std::string bed_header(const Options& o) {
    std::ostringstream h;
    h.precision(17);
    h << "bench_settled_bed bed: particles " << o.particles << ", fines diameter " << o.fines_diameter << " m";
    return h.str();
}

[[noreturn]] void bed_error(const std::string& why) {
    std::fprintf(stderr, "bench_settled_bed: --bed: %s\n", why.c_str());
    std::exit(1);
}

// The settled bed: from o.bed_path when it exists, else built (and saved there when asked).
void settled_bed(System& sys, const Options& o) {
    const Box box = set_up_box(sys, o);
    if (!o.bed_path.empty()) {
        std::ifstream in(o.bed_path, std::ios::binary);
        if (in) {
            std::string header;
            std::getline(in, header);
            if (header != bed_header(o))
                bed_error(o.bed_path + " holds another bed (\"" + header + "\"), not the one of these options (\"" +
                          bed_header(o) + "\")");
            try {
                sys.load(in);
            } catch (const std::exception& e) {
                bed_error(o.bed_path + ": " + e.what());
            }
            return;
        }
    }
    fill_and_settle(sys, box);
    if (!o.bed_path.empty()) {
        std::ofstream out(o.bed_path, std::ios::binary);
        out << bed_header(o) << "\n";
        sys.save(out);
        if (!out) bed_error("cannot write " + o.bed_path);
    }
}

// FNV-1a of the whole saved state: equal digests mean bit-identical runs (builds, thread counts).
unsigned long long state_digest(const System& sys) {
    std::stringstream out;
    sys.save(out);
    unsigned long long h = 1469598103934665603ULL;
    for (const char c : out.str()) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ULL;
    return h;
}

double time_steps(System& sys, long long steps) {
    const auto t0 = std::chrono::steady_clock::now();
    sys.run(steps);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Per fixed thread count (1 and 2, or --thread-counts), round by round, every pair-kernel width
// from the same state: medians and the paired ratio to the first width.
void time_kernel_widths(System& sys, const std::string& state, const Options& o) {
    const std::size_t widths = o.kernel_lanes.size();
    for (const int threads : o.thread_counts.empty() ? std::vector<int>{1, 2} : o.thread_counts) {
        std::vector<std::vector<double>> rates(widths);
        for (long long round = 1; round <= o.repeats; ++round)
            for (std::size_t w = 0; w < widths; ++w) {
                limit_kernel_lanes(o.kernel_lanes[w]);
                std::stringstream in(state);
                sys.load(in);
                sys.set_threads(threads);
                sys.set_adapt_threads(false);
                const long long rebuilds0 = sys.rebuild_count();
                const double wall = time_steps(sys, o.steps);
                const double r = static_cast<double>(sys.particles.size()) * static_cast<double>(o.steps) / wall;
                rates[w].push_back(r);
                std::printf("threads %d, kernel lanes %d (runs %d), round %lld: %lld steps in %.3f s -> %.3e "
                            "particle-steps/s (%lld rebuilds), state digest %016llx\n",
                            threads, o.kernel_lanes[w], kernel_lanes(), round, o.steps, wall, r,
                            sys.rebuild_count() - rebuilds0, state_digest(sys));
            }
        auto median = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            const std::size_t n = v.size();
            return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
        };
        for (std::size_t w = 0; w < widths; ++w) {
            std::printf("threads %d, kernel lanes %d: median %.3e particle-steps/s", threads, o.kernel_lanes[w],
                        median(rates[w]));
            if (w > 0) {  // paired: the rounds ran side by side
                std::vector<double> ratio;
                for (long long r = 0; r < o.repeats; ++r) ratio.push_back(rates[0][r] / rates[w][r]);
                std::printf(", lanes %d / lanes %d: median paired ratio %.3f (min %.3f, max %.3f)", o.kernel_lanes[0],
                            o.kernel_lanes[w], median(ratio), *std::min_element(ratio.begin(), ratio.end()),
                            *std::max_element(ratio.begin(), ratio.end()));
            }
            std::printf("\n");
        }
    }
    limit_kernel_lanes(0);
}

}  // namespace

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const Options o = parse(argc, argv);
    SystemSettings s;
    s.time_step_s = 1e-5;
    s.skin_m = 0.4 * o.fines_diameter;
    // (The bed is the same at any thread count; with counts given, it starts at the first, so a
    // 1-thread profile has no idle OpenMP threads spinning beside it.)
    s.threads = o.thread_counts.empty() ? 2 : o.thread_counts.front();
    s.adapt_threads = false;   // fixed thread counts: this program measures them
    System sys(s);
    settled_bed(sys, o);
    std::printf("settled bed: %zu particles, %d contacts, %zu neighbour pairs, %.3f s simulated, KE %.3e J\n",
                sys.particles.size(), sys.contact_count(), sys.neighbors().pair_count(), sys.time(), sys.kinetic_energy());

    std::stringstream snapshot;  // both thread counts start from the same state
    sys.save(snapshot);
    const std::string state = snapshot.str();
    // What a checkpoint of this bed costs (the silo run adds its phase and time series to it).
    std::printf("saved state: %zu bytes, %.0f bytes per particle\n", state.size(),
                static_cast<double>(state.size()) / static_cast<double>(sys.particles.size()));
    struct Config {
        int threads;
        bool adapt;
        const char* label;
    };
    if (!o.kernel_lanes.empty()) {
        time_kernel_widths(sys, state, o);
        return 0;
    }
    std::vector<Config> configs;
    std::vector<std::string> labels;
    for (int t : o.thread_counts) labels.push_back("threads " + std::to_string(t));
    for (std::size_t k = 0; k < o.thread_counts.size(); ++k) configs.push_back({o.thread_counts[k], false, labels[k].c_str()});
    // By default fixed counts first (the engine's speed), then 2 threads as runs use them:
    // System::run drops to one thread while that is faster (on a loaded machine).
    if (configs.empty())
        configs = {Config{1, false, "threads 1"}, Config{2, false, "threads 2"}, Config{2, true, "threads 2, adaptive"}};
    double rate[3] = {0, 0, 0};
    std::vector<unsigned long long> digests;
    for (const Config& config : configs) {
        std::stringstream in(state);
        sys.load(in);
        sys.set_threads(config.threads);
        sys.set_adapt_threads(config.adapt);
        const long long rebuilds0 = sys.rebuild_count();
        const double wall = time_steps(sys, o.steps);
        const double r = static_cast<double>(sys.particles.size()) * static_cast<double>(o.steps) / wall;
        if (!config.adapt && config.threads <= 2) rate[config.threads] = r;
        digests.push_back(state_digest(sys));
        std::printf("%s: %lld steps in %.3f s -> %.3e particle-steps/s (%lld rebuilds), state digest %016llx\n",
                    config.label, o.steps, wall, r, sys.rebuild_count() - rebuilds0, digests.back());
    }
    if (rate[1] > 0 && rate[2] > 0) std::printf("speed-up 2 threads / 1 thread: %.2f\n", rate[2] / rate[1]);
    if (configs.size() > 1) {
        bool same = true;
        for (unsigned long long d : digests) same = same && d == digests.front();
        std::printf("final states bit-identical across the thread counts: %s\n", same ? "yes" : "NO");
        if (!same) return 3;
    }
}
