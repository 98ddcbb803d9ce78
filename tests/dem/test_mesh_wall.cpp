#include "dem/mesh_wall.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>  // cross()
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <set>

namespace granary::dem {
namespace {

// Unit square in z = 0 split along the diagonal (0,0)-(1,1).
std::vector<Triangle> flat_square() {
    const Vec3 a(0, 0, 0), b(1, 0, 0), c(1, 1, 0), d(0, 1, 0);
    return {{{a, b, c}}, {{a, c, d}}};
}

// Closed unit cube, each side split into two triangles, normals outward.
std::vector<Triangle> unit_box() {
    std::vector<Triangle> out;
    auto quad = [&](Vec3 a, Vec3 b, Vec3 c, Vec3 d) {
        out.push_back({{a, b, c}});
        out.push_back({{a, c, d}});
    };
    const Vec3 p000(0, 0, 0), p100(1, 0, 0), p110(1, 1, 0), p010(0, 1, 0);
    const Vec3 p001(0, 0, 1), p101(1, 0, 1), p111(1, 1, 1), p011(0, 1, 1);
    quad(p000, p010, p110, p100);  // z = 0
    quad(p001, p101, p111, p011);  // z = 1
    quad(p000, p100, p101, p001);  // y = 0
    quad(p010, p011, p111, p110);  // y = 1
    quad(p000, p001, p011, p010);  // x = 0
    quad(p100, p110, p111, p101);  // x = 1
    return out;
}

std::vector<WallTouch> touches_of(const MeshWall& wall, const Vec3& x, double radius) {
    std::vector<int> candidates;
    wall.candidates(x, 1.5 * radius, candidates);
    std::vector<WallTouch> out;
    wall.touches(x, radius, candidates, out);
    return out;
}

void expect_near(const Vec3& a, const Vec3& b, double tol = 1e-12) {
    EXPECT_LT((a - b).norm(), tol) << "got " << a.transpose() << ", expected " << b.transpose();
}

TEST(ClosestPointOnTriangle, NamesTheRegion) {
    const Triangle t{{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}};
    struct Case {
        Vec3 p, point;
        FeatureKind region;
        int local;
    };
    const Case cases[] = {
        {{0.2, 0.2, 1}, {0.2, 0.2, 0}, FeatureKind::face, 0},
        {{0.5, -1, 0}, {0.5, 0, 0}, FeatureKind::edge, 0},
        {{1, 1, 0}, {0.5, 0.5, 0}, FeatureKind::edge, 1},
        {{-1, 0.5, 0}, {0, 0.5, 0}, FeatureKind::edge, 2},
        {{-1, -1, 2}, {0, 0, 0}, FeatureKind::vertex, 0},
        {{3, -1, 0}, {1, 0, 0}, FeatureKind::vertex, 1},
        {{-1, 3, 0}, {0, 1, 0}, FeatureKind::vertex, 2},
    };
    for (const Case& c : cases) {
        const TrianglePoint hit = closest_point_on_triangle(c.p, t);
        expect_near(hit.point, c.point);
        EXPECT_EQ(hit.region, c.region) << c.p.transpose();
        EXPECT_EQ(hit.local, c.local) << c.p.transpose();
    }
}

TEST(MeshWall, FlatSquareClassification) {
    const MeshWall wall(0, "square", flat_square());
    ASSERT_EQ(wall.num_faces(), 2);
    ASSERT_EQ(wall.num_vertices(), 4);
    ASSERT_EQ(wall.num_edges(), 5);
    int inactive = 0;
    for (int e = 0; e < wall.num_edges(); ++e) {
        if (wall.edge_active(e)) continue;
        ++inactive;
        const auto [a, b] = wall.edge_vertices(e);
        expect_near(wall.vertex(a), Vec3(0, 0, 0));
        expect_near(wall.vertex(b), Vec3(1, 1, 0));
    }
    EXPECT_EQ(inactive, 1);
    // Corners of a flat sheet are on its boundary: still real features.
    for (int v = 0; v < wall.num_vertices(); ++v) EXPECT_TRUE(wall.vertex_active(v));
    EXPECT_EQ(wall.face_feature(0), 0);
    EXPECT_EQ(wall.face_feature(1), 0);  // one flat patch
}

TEST(MeshWall, SphereOnCoplanarDiagonalGetsOneFaceContact) {
    const MeshWall wall(0, "square", flat_square());
    for (double s : {0.1, 0.3, 0.5, 0.77, 0.9}) {
        for (double off : {0.0, 1e-13, -1e-13, 1e-9, -1e-9}) {
            const Vec3 x(s + off, s - off, 0.05);
            const auto touches = touches_of(wall, x, 0.1);
            ASSERT_EQ(touches.size(), 1u) << "s = " << s << ", off = " << off;
            EXPECT_EQ(touches[0].feature, wall.face_feature(0));
            expect_near(touches[0].point, Vec3(x.x(), x.y(), 0));
        }
    }
}

TEST(MeshWall, FaceContactKeepsItsFeatureAcrossACoplanarSplit) {
    const MeshWall wall(0, "square", flat_square());
    const auto below = touches_of(wall, Vec3(0.6, 0.4, 0.05), 0.1);  // over face 0
    const auto above = touches_of(wall, Vec3(0.4, 0.6, 0.05), 0.1);  // over face 1
    ASSERT_EQ(below.size(), 1u);
    ASSERT_EQ(above.size(), 1u);
    EXPECT_EQ(below[0].feature, above[0].feature);
    expect_near(above[0].point, Vec3(0.4, 0.6, 0));
}

TEST(MeshWall, SheetBoundaryGivesEdgeAndCornerContacts) {
    const MeshWall wall(0, "square", flat_square());
    const auto edge = touches_of(wall, Vec3(0.5, -0.03, 0.04), 0.1);
    ASSERT_EQ(edge.size(), 1u);
    EXPECT_EQ(wall.decode(edge[0].feature).kind, FeatureKind::edge);
    expect_near(edge[0].point, Vec3(0.5, 0, 0));

    const auto corner = touches_of(wall, Vec3(1.03, 1.04, 0.0), 0.1);
    ASSERT_EQ(corner.size(), 1u);
    const Feature f = wall.decode(corner[0].feature);
    ASSERT_EQ(f.kind, FeatureKind::vertex);
    expect_near(wall.vertex(f.index), Vec3(1, 1, 0));

    EXPECT_TRUE(touches_of(wall, Vec3(0.5, 0.5, 0.2), 0.1).empty());  // distance = r: no contact
}

TEST(MeshWall, ConvexBoxEdgeGivesOneEdgeContact) {
    const MeshWall wall(0, "box", unit_box());
    EXPECT_EQ(wall.num_vertices(), 8);
    EXPECT_EQ(wall.num_edges(), 18);  // 12 box edges + 6 coplanar diagonals
    const auto touches = touches_of(wall, Vec3(1.05, 0.5, 1.04), 0.1);
    ASSERT_EQ(touches.size(), 1u);
    const Feature f = wall.decode(touches[0].feature);
    ASSERT_EQ(f.kind, FeatureKind::edge);
    const auto [a, b] = wall.edge_vertices(f.index);
    EXPECT_DOUBLE_EQ(wall.vertex(a).x(), 1.0);
    EXPECT_DOUBLE_EQ(wall.vertex(a).z(), 1.0);
    EXPECT_DOUBLE_EQ(wall.vertex(b).x(), 1.0);
    EXPECT_DOUBLE_EQ(wall.vertex(b).z(), 1.0);
    expect_near(touches[0].point, Vec3(1, 0.5, 1));
}

TEST(MeshWall, SphereOverAFaceNearAConvexEdgeTouchesOnlyTheFace) {
    // The side's closest point is the edge, but the top face is closer there.
    const MeshWall wall(0, "box", unit_box());
    const auto touches = touches_of(wall, Vec3(0.97, 0.5, 1.05), 0.1);
    ASSERT_EQ(touches.size(), 1u);
    EXPECT_EQ(wall.decode(touches[0].feature).kind, FeatureKind::face);
    expect_near(touches[0].point, Vec3(0.97, 0.5, 1));
}

TEST(MeshWall, ConvexBoxCornerGivesOneVertexContact) {
    const MeshWall wall(0, "box", unit_box());
    const auto touches = touches_of(wall, Vec3(1.05, 1.04, 1.03), 0.1);
    ASSERT_EQ(touches.size(), 1u);
    const Feature f = wall.decode(touches[0].feature);
    ASSERT_EQ(f.kind, FeatureKind::vertex);
    expect_near(wall.vertex(f.index), Vec3(1, 1, 1));
}

TEST(MeshWall, ConcaveCornerGivesOneContactPerFaceTouched) {
    const MeshWall wall(0, "box", unit_box());
    const Vec3 x(0.05, 0.06, 0.07);
    const auto touches = touches_of(wall, x, 0.1);
    ASSERT_EQ(touches.size(), 3u);
    std::set<int> features;
    for (const WallTouch& t : touches) {
        EXPECT_EQ(wall.decode(t.feature).kind, FeatureKind::face);
        features.insert(t.feature);
    }
    EXPECT_EQ(features.size(), 3u);
    for (const Vec3& expected : {Vec3(0, 0.06, 0.07), Vec3(0.05, 0, 0.07), Vec3(0.05, 0.06, 0)}) {
        const auto found = std::count_if(touches.begin(), touches.end(), [&](const WallTouch& t) {
            return (t.point - expected).norm() < 1e-12;
        });
        EXPECT_EQ(found, 1) << expected.transpose();
    }

    // Along a concave edge: the floor and the wall.
    EXPECT_EQ(touches_of(wall, Vec3(0.05, 0.5, 0.06), 0.1).size(), 2u);
}

// Outside a convex mesh the distance has one minimum: exactly one contact, at the box's closest
// point; inside, one contact per side within reach. Points on region boundaries (diagonals,
// edge wedges, round-off either side) are where a face/edge/corner choice could go twice or
// not at all.
TEST(MeshWall, BoxContactsMatchTheExactGeometryEverywhere) {
    const MeshWall wall(0, "box", unit_box());
    const double r = 0.15;
    std::mt19937 rng(19);
    std::uniform_real_distribution<double> u(-0.12, 1.12), unit(0.0, 1.0);
    std::vector<Vec3> points;
    for (int i = 0; i < 20000; ++i) points.emplace_back(u(rng), u(rng), u(rng));
    for (double tiny : {0.0, 1e-15, -1e-15, 1e-12, -1e-12}) {
        for (int i = 0; i < 200; ++i) {
            const double s = unit(rng), h = 0.1 * unit(rng);
            points.emplace_back(s, s + tiny, 1 + h);           // over a top diagonal
            points.emplace_back(1 + h + tiny, s, 1 + h);       // edge wedge, 45 degrees
            points.emplace_back(1 + tiny, s, 1 + h);           // edge wedge boundary
            points.emplace_back(1 + h, 1 + tiny, 1 + h * s);   // corner region boundary
            points.emplace_back(s, 1 - h + tiny, 1 - h);       // inside, bisector of an edge
            points.emplace_back(h, h + tiny, h);               // inside, towards a corner
        }
    }
    for (const Vec3& x : points) {
        const auto touches = touches_of(wall, x, r);
        const bool inside = (x.array() > 0.0).all() && (x.array() < 1.0).all();
        if (!inside) {
            const Vec3 exact = x.cwiseMax(Vec3::Zero()).cwiseMin(Vec3::Ones());
            ASSERT_EQ(touches.size(), (x - exact).norm() < r ? 1u : 0u) << x.transpose();
            if (!touches.empty()) expect_near(touches[0].point, exact);
            continue;
        }
        std::size_t sides = 0;
        for (int a = 0; a < 3; ++a) sides += (x[a] < r) + (1 - x[a] < r);
        ASSERT_EQ(touches.size(), sides) << x.transpose();
        for (const WallTouch& t : touches) EXPECT_EQ(wall.decode(t.feature).kind, FeatureKind::face);
    }
}

TEST(MeshWall, DuplicateFacetsGiveOneContact) {
    auto triangles = flat_square();
    triangles.push_back(triangles[0]);
    const MeshWall wall(0, "doubled", triangles);
    EXPECT_EQ(touches_of(wall, Vec3(0.7, 0.2, 0.05), 0.1).size(), 1u);
}

TEST(MeshWall, WeldsNearbyCornersAndKeepsDegenerateFacesInert) {
    auto triangles = flat_square();
    triangles[1].v[1] += Vec3(2e-9, -1e-9, 1e-9);  // float round-off in a file
    triangles.push_back({{Vec3(0, 0, 0), Vec3(0.5, 0, 0), Vec3(1, 0, 0)}});  // zero area
    const MeshWall wall(0, "square", triangles);
    EXPECT_EQ(wall.num_faces(), 3);
    EXPECT_EQ(wall.num_vertices(), 5);  // 4 corners + the sliver's middle
    EXPECT_FALSE(wall.degenerate(0));
    EXPECT_TRUE(wall.degenerate(2));
    EXPECT_EQ(wall.face_feature(1), 0);  // the diagonal is still coplanar
    const auto touches = touches_of(wall, Vec3(0.5, -0.02, 0.02), 0.1);
    ASSERT_EQ(touches.size(), 1u);  // the boundary edge, not the sliver
    expect_near(touches[0].point, Vec3(0.5, 0, 0), 1e-8);
}

TEST(MeshWall, FeatureIdsAreStable) {
    const auto triangles = unit_box();
    const MeshWall a(0, "box", triangles), b(0, "box", triangles);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.2, 1.2);
    for (int i = 0; i < 2000; ++i) {
        const Vec3 x(u(rng), u(rng), u(rng));
        const auto ta = touches_of(a, x, 0.15), tb = touches_of(b, x, 0.15);
        ASSERT_EQ(ta.size(), tb.size());
        for (std::size_t k = 0; k < ta.size(); ++k) {
            EXPECT_EQ(ta[k].feature, tb[k].feature);
            const Feature f = a.decode(ta[k].feature);
            const int index_back = f.kind == FeatureKind::face   ? a.face_feature(f.index)
                                   : f.kind == FeatureKind::edge ? a.edge_feature(f.index)
                                                                 : a.vertex_feature(f.index);
            EXPECT_EQ(index_back, ta[k].feature);
        }
    }
    // Face features name the lowest face of each side: the sides are input pairs (2k, 2k+1).
    for (int f = 0; f < a.num_faces(); ++f) EXPECT_EQ(a.face_feature(f), f - f % 2);
    EXPECT_EQ(a.edge_feature(0), a.num_faces());
    EXPECT_EQ(a.vertex_feature(0), a.num_faces() + a.num_edges());
}

TEST(MeshWall, CandidatesAreTheFacesWithinRange) {
    const SiloMesh silo = make_silo_mesh(0.075, 0.0, 0.2165, 0.0145, -0.086403, 96);
    for (const auto* triangles : {&silo.bin, &silo.hopper}) {
        const MeshWall wall(0, "silo", *triangles);
        std::mt19937 rng(11);
        std::uniform_real_distribution<double> xy(-0.085, 0.085), z(-0.1, 0.23);
        for (int i = 0; i < 3000; ++i) {
            const Vec3 x(xy(rng), xy(rng), z(rng));
            const double range = 0.004;
            std::vector<int> expected;
            for (int f = 0; f < wall.num_faces(); ++f)
                if ((closest_point_on_triangle(x, wall.triangle(f)).point - x).squaredNorm() < range * range)
                    expected.push_back(f);
            std::vector<int> found;
            wall.candidates(x, range, found);
            ASSERT_EQ(found, expected) << x.transpose();
        }
    }
    const MeshWall square(0, "square", flat_square());
    std::vector<int> none;
    square.candidates(Vec3(5, 5, 5), 0.1, none);
    EXPECT_TRUE(none.empty());
}

TEST(SiloMesh, ShapeAndClassification) {
    const double R = 0.075, r_out = 0.0145, z_out = -0.086403, top = 0.2165;
    const int n = 96;
    const SiloMesh silo = make_silo_mesh(R, 0.0, top, r_out, z_out, n);
    ASSERT_EQ(silo.bin.size(), 2u * n);
    ASSERT_EQ(silo.hopper.size(), 2u * n);
    for (const Triangle& t : silo.hopper) {
        for (const Vec3& p : t.v) {
            const double rho = std::hypot(p.x(), p.y());
            EXPECT_TRUE((std::abs(rho - R) < 1e-15 && p.z() == 0.0) ||
                        (std::abs(rho - r_out) < 1e-15 && p.z() == z_out));
        }
        // Normals point away from the axis.
        const Vec3 centre = (t.v[0] + t.v[1] + t.v[2]) / 3.0;
        const Vec3 normal = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]);
        EXPECT_GT(normal.x() * centre.x() + normal.y() * centre.y(), 0.0);
    }
    const MeshWall bin(0, "bin", silo.bin);
    EXPECT_EQ(bin.num_vertices(), 2 * n);
    EXPECT_EQ(bin.num_edges(), 4 * n);  // n diagonals, n creases, 2 n rim edges
    int inactive = 0;
    for (int e = 0; e < bin.num_edges(); ++e) inactive += !bin.edge_active(e);
    EXPECT_EQ(inactive, n);  // the 3.75 degree creases stay edges
}

TEST(SiloMesh, ContactsMatchTheAnalyticWallsWithinTheFacetSagitta) {
    const double R = 0.075, r_out = 0.0145, z_out = -0.086403, n = 96;
    const SiloMesh silo = make_silo_mesh(R, 0.0, 0.2165, r_out, z_out, n);
    const MeshWall bin(0, "bin", silo.bin), hopper(0, "hopper", silo.hopper);
    const CylinderWall cylinder(0, "cylinder", 0, 0, R, 0.0, 0.2165);
    const ConeWall cone(0, "cone", 0, 0, z_out, r_out, 0.0, R);
    const double sagitta = R * (1 - std::cos(std::numbers::pi / n));
    const double radius = 0.00184;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> angle(0, 2 * std::numbers::pi), gap(0.3, 0.9);
    for (int i = 0; i < 500; ++i) {
        const double a = angle(rng), g = gap(rng) * radius;
        const Vec3 in_bin((R - g) * std::cos(a), (R - g) * std::sin(a), 0.1);
        const auto touches = touches_of(bin, in_bin, radius);
        ASSERT_GE(touches.size(), 1u);
        ASSERT_LE(touches.size(), 2u);  // two facets near a crease
        Vec3 exact;
        cylinder.closest_point(in_bin, exact);
        for (const WallTouch& t : touches) EXPECT_LT((t.point - exact).norm(), 3 * sagitta + 1e-3 * radius);

        // Halfway down the hopper, pushed in along the cone's normal.
        const double zc = 0.5 * z_out, rc = 0.5 * (R + r_out);
        const double tilt = std::atan2(R - r_out, -z_out);  // 35 degrees from the vertical
        const Vec3 on_cone(rc * std::cos(a), rc * std::sin(a), zc);
        const Vec3 inward(-std::cos(tilt) * std::cos(a), -std::cos(tilt) * std::sin(a), std::sin(tilt));
        const Vec3 in_hopper = on_cone + g * inward;
        const auto hopper_touches = touches_of(hopper, in_hopper, radius);
        ASSERT_GE(hopper_touches.size(), 1u);
        cone.closest_point(in_hopper, exact);
        for (const WallTouch& t : hopper_touches) EXPECT_LT((t.point - exact).norm(), 3 * sagitta);
    }
}

TEST(SiloMesh, InsideACreaseTouchesBothFacetsOutsideItTouchesTheEdge) {
    const double R = 0.075;
    const SiloMesh silo = make_silo_mesh(R, 0.0, 0.2165, 0.0145, -0.086403, 96);
    const MeshWall bin(0, "bin", silo.bin);
    const double radius = 0.00184;
    // The corner at angle 0 is a crease: concave from inside, convex from outside.
    const auto inside = touches_of(bin, Vec3(R - 0.5 * radius, 0, 0.1), radius);
    ASSERT_EQ(inside.size(), 2u);
    for (const WallTouch& t : inside) EXPECT_EQ(bin.decode(t.feature).kind, FeatureKind::face);
    EXPECT_NE(inside[0].feature, inside[1].feature);

    const auto outside = touches_of(bin, Vec3(R + 0.5 * radius, 0, 0.1), radius);
    ASSERT_EQ(outside.size(), 1u);
    EXPECT_EQ(bin.decode(outside[0].feature).kind, FeatureKind::edge);
    expect_near(outside[0].point, Vec3(R, 0, 0.1), 1e-15);
}

TEST(SiloMesh, RejectsBadGeometry) {
    EXPECT_THROW(make_silo_mesh(0.075, 0, 0.2, 0.0145, -0.08, 2), std::invalid_argument);
    EXPECT_THROW(make_silo_mesh(0.075, 0, 0.2, 0.08, -0.08, 96), std::invalid_argument);
    EXPECT_THROW(make_silo_mesh(0.075, 0, 0.2, 0.0145, 0.1, 96), std::invalid_argument);
    EXPECT_THROW(MeshWall(0, "empty", std::vector<Triangle>{}), std::invalid_argument);
}

}  // namespace
}  // namespace granary::dem
