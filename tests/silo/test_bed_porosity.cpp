// silo/bed_porosity.hpp: the Monte Carlo porosity of a bed's interior.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "silo/bed_porosity.hpp"

namespace granary::silo {
namespace {

SiloLayout cylinder() {
    SiloLayout l;
    l.bin_radius_m = 0.05;
    l.bin_top_z_m = 0.2;
    l.outlet_radius_m = 0.01;
    l.outlet_z_m = -0.001;
    l.hopper_angle_rad = 0.0;
    return l;
}

// Spheres of radius r on a simple cubic lattice of spacing 2 r (touching): porosity 1 - pi/6.
dem::ParticleStore lattice(double r_m) {
    dem::ParticleStore p;
    const SiloLayout l = cylinder();
    for (double z = r_m; z < 0.06; z += 2 * r_m)
        for (double y = -l.bin_radius_m; y <= l.bin_radius_m; y += 2 * r_m)
            for (double x = -l.bin_radius_m; x <= l.bin_radius_m; x += 2 * r_m)
                if (std::hypot(x, y) < l.bin_radius_m - r_m) p.add(dem::Vec3(x, y, z), dem::Vec3::Zero(), r_m, 0, 1000.0);
    return p;
}

TEST(BedPorosity, ASimpleCubicLatticeHasOneMinusPiOverSix) {
    const dem::ParticleStore p = lattice(0.002);
    const PorosityMeasurement m = measure_bed_porosity(p, cylinder(), 0.006, 100000);
    ASSERT_TRUE(m.valid);
    EXPECT_NEAR(m.porosity, 1.0 - std::numbers::pi / 6.0, 4.0 * m.standard_error + 1e-3) << m.standard_error;
}

// A grain far from the bed (one that escaped the walls) spreads the spheres' box by five orders of
// magnitude: the cell grid stays bounded by the particle count, and the measurement is the same.
TEST(BedPorosity, AStrayGrainFarAwayChangesNothingAndKeepsTheGridSmall) {
    dem::ParticleStore p = lattice(0.002);
    const PorosityMeasurement before = measure_bed_porosity(p, cylinder(), 0.006, 20000);
    p.add(dem::Vec3(1000.0, -1000.0, 1000.0), dem::Vec3::Zero(), 0.002, 0, 1000.0);
    const PorosityMeasurement after = measure_bed_porosity(p, cylinder(), 0.006, 20000);
    ASSERT_TRUE(after.valid);
    EXPECT_EQ(after.porosity, before.porosity);
    EXPECT_EQ(after.points, before.points);
}

}  // namespace
}  // namespace granary::silo
