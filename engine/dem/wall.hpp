#pragma once
// Walls: a material type, a label, and a geometry that answers "where is the closest point
// of the wall to this sphere". Features name the parts of a wall a sphere can touch (the one
// surface of an analytic wall; a face, edge or corner of a mesh) so each contact keeps its
// own history.
#include <span>
#include <string>
#include <vector>

#include "dem/vec3.hpp"

namespace granary::dem {

struct WallTouch {
    int feature;   // stable key of the touched part (history is kept per feature)
    Vec3 point;    // closest point of the wall to the sphere centre
};

class Wall {
public:
    Wall(int material_type, std::string label) : material_type_(material_type), label_(std::move(label)) {}
    virtual ~Wall() = default;

    // At neighbour rebuilds: the candidate primitives within `range` of x (radius + 2 half-skins).
    virtual void candidates(const Vec3& x, double range, std::vector<int>& out) const = 0;
    // Every step: the contacts of a sphere (centre x, radius r) among its candidates.
    virtual void touches(const Vec3& x, double radius, std::span<const int> candidates,
                         std::vector<WallTouch>& out) const = 0;

    int material_type() const { return material_type_; }
    const std::string& label() const { return label_; }
    bool active() const { return active_; }
    void set_active(bool a) { active_ = a; }

private:
    int material_type_;
    std::string label_;
    bool active_ = true;
};

// An analytic surface with one feature: the closest point is exact.
class AnalyticWall : public Wall {
public:
    using Wall::Wall;
    void candidates(const Vec3& x, double range, std::vector<int>& out) const override;
    void touches(const Vec3& x, double radius, std::span<const int> candidates,
                 std::vector<WallTouch>& out) const override;
    // Closest point of the surface to x; false if x is on the side the wall does not act on.
    virtual bool closest_point(const Vec3& x, Vec3& point) const = 0;
};

// Plane through `point` with unit `normal`. One-sided planes act only on the normal's side.
class PlaneWall : public AnalyticWall {
public:
    PlaneWall(int material_type, std::string label, const Vec3& point, const Vec3& normal,
              bool two_sided);
    bool closest_point(const Vec3& x, Vec3& point) const override;

private:
    Vec3 point_, normal_;
    bool two_sided_;
};

// Cylinder about the z axis through (cx, cy), radius R, between z_min and z_max (open ends).
class CylinderWall : public AnalyticWall {
public:
    CylinderWall(int material_type, std::string label, double cx, double cy, double radius,
                 double z_min, double z_max);
    bool closest_point(const Vec3& x, Vec3& point) const override;

private:
    double cx_, cy_, radius_, z_min_, z_max_;
};

// Cone frustum about the z axis: radius r_a at z_a to radius r_b at z_b (open ends).
class ConeWall : public AnalyticWall {
public:
    ConeWall(int material_type, std::string label, double cx, double cy, double z_a, double r_a,
             double z_b, double r_b);
    bool closest_point(const Vec3& x, Vec3& point) const override;

private:
    double cx_, cy_, z_a_, r_a_, z_b_, r_b_;
};

}  // namespace granary::dem
