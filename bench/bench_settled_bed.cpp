// Engine throughput on a settled bed of the thesis material: 3.68 mm + 1.7 mm spheres,
// 30 % fines by mass, Test 15 coefficients, dt = 1e-5 s, in a box. Prints particle-steps per
// second for 1 and 2 threads (and 2 with the thread governor on, as silo runs use it), measured
// in the same run on the same settled state.
//
//   bench_settled_bed [--particles N] [--steps S] [--fines-diameter D]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "command_line.hpp"
#include "dem/insertion.hpp"
#include "dem/system.hpp"

using namespace granary::dem;

namespace {

struct Options {
    long long particles = 20000;
    long long steps = 2000;
    double fines_diameter = 0.0017;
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
    if (auto code = granary::cli::parse_main(app, argc, argv)) std::exit(*code);
    return o;
}

// A box of side `width`, filled by rain from above and settled.
void build_bed(System& sys, const Options& o) {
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

    auto plan = plan_insertion(species, sys.rng());
    const double r = 0.5 * width;
    const RegionInserter inserter(CylinderRegion{r, r, r * 0.999, 0.0, 3.0 * width}, Vec3(0, 0, -0.5));
    while (!plan.empty()) {
        inserter.insert(sys, plan, 5000, species);
        sys.run(1000);
    }
    while (sys.kinetic_energy() / static_cast<double>(sys.particles.size()) > 1e-9 && sys.time() < 1.5) sys.run(1000);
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

}  // namespace

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    const Options o = parse(argc, argv);
    SystemSettings s;
    s.time_step_s = 1e-5;
    s.skin_m = 0.4 * o.fines_diameter;
    s.threads = 2;
    s.adapt_threads = false;   // fixed thread counts: this program measures them
    System sys(s);
    build_bed(sys, o);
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
    double rate[3] = {0, 0, 0};
    // Fixed counts first (the engine's speed), then 2 threads as runs use them: System::run drops
    // to one thread while that is faster (on a loaded machine).
    for (const Config& config : {Config{1, false, "threads 1"}, Config{2, false, "threads 2"},
                                 Config{2, true, "threads 2, adaptive"}}) {
        std::stringstream in(state);
        sys.load(in);
        sys.set_threads(config.threads);
        sys.set_adapt_threads(config.adapt);
        const long long rebuilds0 = sys.rebuild_count();
        const double wall = time_steps(sys, o.steps);
        const double r = static_cast<double>(sys.particles.size()) * static_cast<double>(o.steps) / wall;
        if (!config.adapt) rate[config.threads] = r;
        std::printf("%s: %lld steps in %.3f s -> %.3e particle-steps/s (%lld rebuilds), state digest %016llx\n",
                    config.label, o.steps, wall, r, sys.rebuild_count() - rebuilds0, state_digest(sys));
    }
    std::printf("speed-up 2 threads / 1 thread: %.2f\n", rate[2] / rate[1]);
}
