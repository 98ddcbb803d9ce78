// Analytic walls: the closest point each returns is the exact closest point of the surface,
// and the one-sided plane acts only on its normal's side.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "dem/rng.hpp"
#include "dem/wall.hpp"

namespace granary::dem {
namespace {

// Brute force over a fine sampling of a surface of revolution about the z axis through
// (cx, cy), given as a polyline (rho, z) in its half-planes.
double sampled_distance(const Vec3& x, double cx, double cy, const std::vector<std::pair<double, double>>& profile) {
    double best = std::numeric_limits<double>::max();
    const int n_phi = 720, n_t = 400;
    for (int a = 0; a < n_phi; ++a) {
        const double phi = 2 * std::numbers::pi * a / n_phi;
        for (std::size_t s = 0; s + 1 < profile.size(); ++s)
            for (int k = 0; k <= n_t; ++k) {
                const double t = static_cast<double>(k) / n_t;
                const double rho = profile[s].first + t * (profile[s + 1].first - profile[s].first);
                const double z = profile[s].second + t * (profile[s + 1].second - profile[s].second);
                const Vec3 p(cx + rho * std::cos(phi), cy + rho * std::sin(phi), z);
                best = std::min(best, (x - p).norm());
            }
    }
    return best;
}

TEST(ContactWalls, PlaneWallActsOnlyOnItsNormalSideUnlessTwoSided) {
    const PlaneWall one(0, "floor", Vec3(0, 0, 1), Vec3(0, 0, 2), false);  // normal normalised
    const PlaneWall two(0, "stopper", Vec3(0, 0, 1), Vec3(0, 0, 1), true);
    Vec3 p;
    ASSERT_TRUE(one.closest_point(Vec3(0.3, -0.2, 1.5), p));
    EXPECT_EQ(p, Vec3(0.3, -0.2, 1.0));
    EXPECT_FALSE(one.closest_point(Vec3(0.3, -0.2, 0.9), p));
    ASSERT_TRUE(two.closest_point(Vec3(0.3, -0.2, 0.9), p));
    EXPECT_NEAR((p - Vec3(0.3, -0.2, 1.0)).norm(), 0.0, 1e-15);
    std::vector<int> c;
    one.candidates(Vec3(0, 0, 1.004), 0.005, c);
    EXPECT_EQ(c.size(), 1u);
    std::vector<WallTouch> t;
    one.touches(Vec3(0, 0, 1.004), 0.003, c, t);
    EXPECT_TRUE(t.empty());
    one.touches(Vec3(0, 0, 1.002), 0.003, c, t);
    EXPECT_EQ(t.size(), 1u);
}

TEST(ContactWalls, CylinderWallClosestPointIsExactInsideOutsideAndBeyondTheRims) {
    const double cx = 0.01, cy = -0.02, radius = 0.05, z0 = 0.0, z1 = 0.1;
    const CylinderWall wall(0, "barrel", cx, cy, radius, z0, z1);
    Rng rng(3);
    for (int k = 0; k < 40; ++k) {
        const Vec3 x(cx + rng.uniform(-0.08, 0.08), cy + rng.uniform(-0.08, 0.08), rng.uniform(-0.05, 0.15));
        Vec3 p;
        ASSERT_TRUE(wall.closest_point(x, p));
        const double exact = sampled_distance(x, cx, cy, {{radius, z0}, {radius, z1}});
        EXPECT_NEAR((x - p).norm(), exact, 5e-4 * radius) << x.transpose();
        EXPECT_NEAR(std::hypot(p.x() - cx, p.y() - cy), radius, 1e-12);
    }
}

TEST(ContactWalls, ConeWallClosestPointIsExactOnTheFrustumAndAtItsRims) {
    // A hopper: radius 0.05 at z = 0.1 narrowing to 0.01 at z = 0.
    const double cx = 0.0, cy = 0.0;
    const ConeWall wall(0, "hopper", cx, cy, 0.0, 0.01, 0.1, 0.05);
    Rng rng(4);
    for (int k = 0; k < 40; ++k) {
        const Vec3 x(rng.uniform(-0.07, 0.07), rng.uniform(-0.07, 0.07), rng.uniform(-0.03, 0.13));
        Vec3 p;
        ASSERT_TRUE(wall.closest_point(x, p));
        const double exact = sampled_distance(x, cx, cy, {{0.01, 0.0}, {0.05, 0.1}});
        EXPECT_NEAR((x - p).norm(), exact, 2e-4 * 0.05) << x.transpose();
    }
}

}  // namespace
}  // namespace granary::dem
