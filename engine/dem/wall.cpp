#include "dem/wall.hpp"

#include <algorithm>
#include <cmath>

namespace granary::dem {

void AnalyticWall::candidates(const Vec3& x, double range, std::vector<int>& out) const {
    Vec3 p;
    if (closest_point(x, p) && (x - p).squaredNorm() < range * range) out.push_back(0);
}

void AnalyticWall::touches(const Vec3& x, double radius, std::span<const int> candidates,
                           std::vector<WallTouch>& out) const {
    if (candidates.empty()) return;
    Vec3 p;
    if (closest_point(x, p) && (x - p).squaredNorm() < radius * radius) out.push_back({0, p});
}

PlaneWall::PlaneWall(int material_type, std::string label, const Vec3& point, const Vec3& normal,
                     bool two_sided)
    : AnalyticWall(material_type, std::move(label)), point_(point), normal_(normal.normalized()),
      two_sided_(two_sided) {}

bool PlaneWall::closest_point(const Vec3& x, Vec3& point) const {
    const double d = (x - point_).dot(normal_);
    if (!two_sided_ && d < 0.0) return false;
    point = x - d * normal_;
    return true;
}

CylinderWall::CylinderWall(int material_type, std::string label, double cx, double cy,
                           double radius, double z_min, double z_max)
    : AnalyticWall(material_type, std::move(label)), cx_(cx), cy_(cy), radius_(radius),
      z_min_(z_min), z_max_(z_max) {}

namespace {
// Unit radial direction of x about the axis; any direction on the axis itself.
void radial_direction(const Vec3& x, double cx, double cy, double& rho, double& ux, double& uy) {
    const double dx = x.x() - cx, dy = x.y() - cy;
    rho = std::hypot(dx, dy);
    if (rho > 0.0) {
        ux = dx / rho;
        uy = dy / rho;
    } else {
        ux = 1.0;
        uy = 0.0;
    }
}
}  // namespace

bool CylinderWall::closest_point(const Vec3& x, Vec3& point) const {
    double rho, ux, uy;
    radial_direction(x, cx_, cy_, rho, ux, uy);
    const double z = std::clamp(x.z(), z_min_, z_max_);  // beyond the ends: the rim
    point = Vec3(cx_ + radius_ * ux, cy_ + radius_ * uy, z);
    return true;
}

ConeWall::ConeWall(int material_type, std::string label, double cx, double cy, double z_a,
                   double r_a, double z_b, double r_b)
    : AnalyticWall(material_type, std::move(label)), cx_(cx), cy_(cy), z_a_(z_a), r_a_(r_a),
      z_b_(z_b), r_b_(r_b) {}

bool ConeWall::closest_point(const Vec3& x, Vec3& point) const {
    // In the half-plane (rho, z) through x the frustum is the segment (r_a, z_a)-(r_b, z_b).
    double rho, ux, uy;
    radial_direction(x, cx_, cy_, rho, ux, uy);
    const double sr = r_b_ - r_a_, sz = z_b_ - z_a_;
    const double t = std::clamp(((rho - r_a_) * sr + (x.z() - z_a_) * sz) / (sr * sr + sz * sz), 0.0, 1.0);
    const double r = r_a_ + t * sr, z = z_a_ + t * sz;
    point = Vec3(cx_ + r * ux, cy_ + r * uy, z);
    return true;
}

}  // namespace granary::dem
