// What the particle_shape candidate does to the twin experiments' tiny silo (test_diagnosis_support.hpp):
// rows of three spheres, length / width 2.6 (coarse) and 2.0 (fines), against spheres of the same
// volume, four seeds each.
//
// Found while building a hidden-shape twin test: at this scale shape acts through the outlet only.
// Through the 16 mm outlet (6.4 coarse diameters) the rods interlock and arch, and the mean flow
// over three seeds dropped by 9-20 % (round-off changes of the integrator moved it within that
// range); through a 20 mm outlet they flow like spheres and the phi_F/phi_F0 curves stay within
// the seed spread. The drop is heavy-tailed (single runs from -5 % to -45 %), and the diagnosis's
// two probes per parameter did not recover the hidden aspect ratios from it, so there is no
// hidden-shape twin test; the decision logic for shape is tested on the synthetic engine
// (DiagnosisLogic.NamesHiddenParticleShape).
#include <gtest/gtest.h>

#include "test_diagnosis_support.hpp"

using namespace granary::silo;
using namespace granary::diagnosis;
using namespace granary::diagnosis::test;

namespace {
double mean_flow(const std::vector<SiloResult>& runs) {
    double sum = 0;
    int n = 0;
    for (const SiloResult& r : runs) {
        EXPECT_TRUE(r.flow.valid) << r.case_name << " seed replicate " << r.replicate;
        if (r.flow.valid) sum += r.flow.rate_kg_s, ++n;
    }
    return n > 0 ? sum / n : 0.0;
}
}  // namespace

TEST(ParticleShape, RodsArchAndSlowTheTinySiloThroughItsOutlet) {
    std::vector<SiloCase> spheres, rods;
    for (std::uint64_t seed : {101u, 102u, 103u, 104u}) {
        SiloCase c = tiny_case("f0.10", 0.1);
        c.run.seed = seed;
        // The rods' fines members (0.75 mm) have a Rayleigh time of 33 us: at the tiny case's
        // 20 us (60 %, above the 50 % the engine warns at) a rod squeezed at the stopper during
        // the fill now and then spun up to 5e4 rad/s and flew out of the silo (1 run in 12 seeds
        // with fixed skins, 2 with speed skins of cap 4). At 10 us (30 %) none did.
        c.run.time_step_s = 1e-5;
        spheres.push_back(c);
        c = find_candidate("particle_shape")->apply(c, {2.6, 2.0});
        rods.push_back(c);
    }
    const DiagnosisRunner runner = make_local_runner(2, 1);
    const double sphere_flow = mean_flow(runner(spheres));
    const std::vector<SiloResult> rod_runs = runner(rods);
    const double rod_flow = mean_flow(rod_runs);
    std::printf("mean flow: spheres %.5f kg/s, rods %.5f kg/s (%+.1f %%)\n", sphere_flow, rod_flow,
                100 * (rod_flow / sphere_flow - 1));
    EXPECT_LT(rod_flow, 0.95 * sphere_flow);
    for (const SiloResult& r : rod_runs) {
        EXPECT_FALSE(r.jammed);
        EXPECT_NEAR(r.mass_left_kg, 0.0, 1e-12) << "every rod leaves the silo";
    }
}
