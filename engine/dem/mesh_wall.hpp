#pragma once
// Triangle-mesh walls (STL geometry), and the thesis silo as a mesh.
//
// A sphere's contacts with a mesh are the local minima of its distance to the surface: the
// closest point of one triangle counts only if no other triangle sharing that point (the
// neighbours across the edge, or around the corner, it lies on) comes closer, and one contact
// found twice (same feature, or same point) is reported once. That gives the LIGGGHTS
// behaviour of contact-model.md ("Walls"):
//   - an edge shared by two coplanar triangles is invisible: a sphere over it gets one face
//     contact, the same one on either side, so its history survives the crossing;
//   - a convex edge gives one edge contact, and only while the sphere is beyond both faces
//     (a sphere over a face near the edge touches just the face);
//   - at a concave junction (inside the silo) a sphere touches each facet it reaches.
#include <array>
#include <span>
#include <string>
#include <vector>

#include "dem/vec3.hpp"
#include "dem/wall.hpp"

namespace granary::dem {

// One triangle, corners in order (its normal follows the right-hand rule).
struct Triangle {
    std::array<Vec3, 3> v;
};

struct MeshWallOptions {
    double weld_tolerance = 0.0;  // [m] corners closer than this are one vertex; 0: 1e-6 of the
                                  // bounding-box diagonal (STL stores floats)
    double coplanar_angle = 1e-3; // [rad] neighbours whose planes differ by less are coplanar
    double bin_size = 0.0;        // [m] candidate-search grid cell; 0: the typical triangle size
};

// Kind and index of a feature id: face f -> f, edge e -> nF + e, vertex v -> nF + nE + v.
// A face feature is reported as the lowest face index of its flat patch (the faces joined by
// coplanar edges), so a contact sliding across a coplanar split keeps its history.
enum class FeatureKind { face, edge, vertex };
struct Feature {
    FeatureKind kind;
    int index;
};

// Closest point of a triangle to p (Ericson, Real-Time Collision Detection 5.1.5), and where it
// lies: inside the face, on edge `local` (corners local, local+1), or at corner `local`.
struct TrianglePoint {
    Vec3 point;
    FeatureKind region;
    int local;
};
TrianglePoint closest_point_on_triangle(const Vec3& p, const Triangle& t);

class MeshWall : public Wall {
public:
    // Faces keep the input order (face f = triangles[f]); degenerate ones (thinner than the weld
    // tolerance) are kept as inert faces so indices still match the file.
    MeshWall(int material_type, std::string label, std::span<const Triangle> triangles,
             const MeshWallOptions& options = {});

    void candidates(const Vec3& x, double range, std::vector<int>& out) const override;
    void touches(const Vec3& x, double radius, std::span<const int> candidates,
                 std::vector<WallTouch>& out) const override;

    int num_faces() const { return static_cast<int>(faces_.size()); }
    int num_edges() const { return static_cast<int>(edges_.size()); }
    int num_vertices() const { return static_cast<int>(vertices_.size()); }

    Triangle triangle(int f) const;  // after welding
    bool degenerate(int f) const { return face_edges_[f][0] < 0; }
    const Vec3& vertex(int v) const { return vertices_[v]; }
    std::array<int, 2> edge_vertices(int e) const { return edges_[e]; }
    // An edge is inactive if exactly two coplanar faces share it; a vertex is inactive if all
    // its edges are (inside a flat patch). Boundary edges and corners stay active.
    bool edge_active(int e) const { return edge_active_[e] != 0; }
    bool vertex_active(int v) const { return vertex_active_[v] != 0; }

    int face_feature(int f) const { return patch_[f]; }
    int edge_feature(int e) const { return num_faces() + e; }
    int vertex_feature(int v) const { return num_faces() + num_edges() + v; }
    Feature decode(int feature) const;

private:
    // Compressed lists: the items of list i are items[start[i] .. start[i+1]).
    struct Lists {
        std::vector<int> start{0}, items;
        std::span<const int> of(int i) const {
            return {items.data() + start[i], items.data() + start[i + 1]};
        }
    };
    void weld(std::span<const Triangle> triangles, double tolerance);
    void build_edges(double tolerance);
    void classify(double coplanar_angle);
    void build_bins(double bin_size);

    double distance2(int f, const Vec3& x) const;
    bool resolve_feature(int f, const TrianglePoint& hit, const Vec3& x, double tie2,
                         int& feature) const;
    bool no_neighbour_closer(std::span<const int> faces, int self, double d2, const Vec3& x,
                             double tie2) const;
    bool cell_range(const Vec3& lo, const Vec3& hi, std::array<int, 3>& first,
                    std::array<int, 3>& last) const;
    int cell_index(int i, int j, int k) const { return (k * grid_dims_[1] + j) * grid_dims_[0] + i; }

    std::vector<Vec3> vertices_;
    std::vector<std::array<int, 3>> faces_;       // vertex indices
    std::vector<std::array<int, 3>> face_edges_;  // edge i joins corners i and i+1; -1: degenerate
    std::vector<std::array<int, 2>> edges_;       // vertex indices, lower first
    Lists edge_faces_, vertex_faces_;
    std::vector<char> edge_active_, vertex_active_;
    std::vector<int> patch_;  // lowest face index of each face's flat patch
    // What the every-step contact search reads of a face, in one record (two cache lines, rather
    // than a face's vertex indices and then three scattered vertices): its welded corners, and
    // its plane, unit normal n and offset n.a. A sphere farther from the plane than its radius
    // cannot touch the face, which spares most closest-point searches.
    struct FaceGeometry {
        Triangle corners;
        Vec3 normal;
        double offset;
    };
    std::vector<FaceGeometry> geometry_;
    void build_geometry();
    // False when x is farther than distance from face f's plane, so from the face. The margin
    // (far above round-off) leaves every near case to the exact closest-point test, whose
    // outcome is then the same as without this check.
    bool near_plane(int f, const Vec3& x, double distance) const {
        const double from_plane = geometry_[f].normal.dot(x) - geometry_[f].offset;
        return from_plane * from_plane < (1.0 + 1e-6) * distance * distance;
    }

    Vec3 grid_origin_ = Vec3::Zero();
    double cell_ = 1.0;
    std::array<int, 3> grid_dims_{1, 1, 1};
    Lists bins_;  // faces that may lie in each cell
};

// The thesis silo as two meshes with `facets_around` flat facets around the axis (z axis through
// the origin): a cylinder of bin_radius from bin_z_min to bin_z_max, and a cone hopper from
// bin_radius at bin_z_min down to outlet_radius at outlet_z. Corners lie on the circles; each
// facet is a flat quadrilateral split into two triangles; normals point away from the axis.
struct SiloMesh {
    std::vector<Triangle> bin, hopper;
};
SiloMesh make_silo_mesh(double bin_radius, double bin_z_min, double bin_z_max, double outlet_radius,
                        double outlet_z, int facets_around);

}  // namespace granary::dem
