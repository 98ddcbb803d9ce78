#include "dem/mesh_wall.hpp"

#include <Eigen/Geometry>  // cross(), AlignedBox
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <unordered_map>

namespace granary::dem {

namespace {

// Default weld tolerance, as a fraction of the mesh's bounding-box diagonal: STL corners are
// floats (7 digits), so the copies of one corner in its facets agree to about 1e-7 of the size.
constexpr double kAutoWeld = 1e-6;
// Two touches closer than this fraction of the radius are one contact found twice (from both
// sides of an edge, or an edge and the face beside it within round-off): far above the round-off
// of the closest points, far below any real separation between two contacts of one sphere.
constexpr double kSamePoint = 1e-5;
// Upper bound on the candidate grid of an explicit bin size (memory guard).
constexpr double kMaxCells = 16.0e6;

Eigen::AlignedBox3d bounding_box(std::span<const Triangle> triangles) {
    Eigen::AlignedBox3d box;
    for (const Triangle& t : triangles)
        for (const Vec3& p : t.v) box.extend(p);
    return box;
}

// Thinner than the tolerance (or with corners welded together): it has no usable normal.
bool is_degenerate(const Triangle& t, double tolerance) {
    const double longest = std::max({(t.v[1] - t.v[0]).norm(), (t.v[2] - t.v[1]).norm(),
                                     (t.v[0] - t.v[2]).norm()});
    const double twice_area = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]).norm();
    return !(longest > 0.0) || twice_area / longest < tolerance;
}

// Merges corners closer than the tolerance, in input order (the first copy names the vertex).
class VertexWelder {
public:
    VertexWelder(double tolerance, std::vector<Vec3>& vertices)
        : tolerance_(tolerance), vertices_(vertices) {}

    int find_or_add(const Vec3& p) {
        const Key c = key_of(p);
        const int found = find_near(p, c);
        if (found >= 0) return found;
        vertices_.push_back(p);
        const int v = static_cast<int>(vertices_.size()) - 1;
        cells_[c].push_back(v);
        return v;
    }

private:
    struct Key {
        std::int64_t i, j, k;
        bool operator==(const Key&) const = default;
    };
    struct KeyHash {
        std::size_t operator()(const Key& c) const {
            return std::hash<std::int64_t>{}(c.i * 73856093 ^ c.j * 19349663 ^ c.k * 83492791);
        }
    };

    Key key_of(const Vec3& p) const {
        return {static_cast<std::int64_t>(std::floor(p.x() / tolerance_)),
                static_cast<std::int64_t>(std::floor(p.y() / tolerance_)),
                static_cast<std::int64_t>(std::floor(p.z() / tolerance_))};
    }

    // Cells are as wide as the tolerance, so a twin lies in the corner's cell or a neighbour.
    int find_near(const Vec3& p, const Key& c) const {
        int found = -1;
        for (std::int64_t di = -1; di <= 1; ++di)
            for (std::int64_t dj = -1; dj <= 1; ++dj)
                for (std::int64_t dk = -1; dk <= 1; ++dk) {
                    const auto it = cells_.find({c.i + di, c.j + dj, c.k + dk});
                    if (it == cells_.end()) continue;
                    for (int v : it->second)
                        if ((vertices_[v] - p).norm() <= tolerance_ && (found < 0 || v < found))
                            found = v;
                }
        return found;
    }

    double tolerance_;
    std::vector<Vec3>& vertices_;
    std::unordered_map<Key, std::vector<int>, KeyHash> cells_;
};

// Union-find whose root is the lowest member, so a patch is named by its lowest face.
class LowestUnionFind {
public:
    explicit LowestUnionFind(int n) : parent_(n) {
        for (int i = 0; i < n; ++i) parent_[i] = i;
    }
    int root(int i) {
        while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];
        return i;
    }
    void unite(int a, int b) {
        const int ra = root(a), rb = root(b);
        if (ra < rb) parent_[rb] = ra;
        if (rb < ra) parent_[ra] = rb;
    }

private:
    std::vector<int> parent_;
};

template <class Lists>
Lists to_lists(const std::vector<std::vector<int>>& lists) {
    Lists out;
    out.start.reserve(lists.size() + 1);
    for (const auto& items : lists) {
        out.items.insert(out.items.end(), items.begin(), items.end());
        out.start.push_back(static_cast<int>(out.items.size()));
    }
    return out;
}

// One contact found twice is reported once: the same feature (an edge seen from both faces,
// a patch from both sides of a coplanar split), or the same point under two features (an edge
// and the face beside it within round-off). Faces sort before edges before vertices, so the
// face (the longest-lived feature) is the one kept.
void merge_coincident(std::vector<WallTouch>& out, std::size_t begin, const Vec3& x, double tie) {
    if (out.size() - begin < 2) return;  // (most spheres: one touch or none)
    std::sort(out.begin() + begin, out.end(), [&](const WallTouch& a, const WallTouch& b) {
        if (a.feature != b.feature) return a.feature < b.feature;
        return (a.point - x).squaredNorm() < (b.point - x).squaredNorm();
    });
    std::size_t kept = begin;
    for (std::size_t i = begin; i < out.size(); ++i) {
        const bool seen = std::any_of(out.begin() + begin, out.begin() + kept, [&](const WallTouch& k) {
            return k.feature == out[i].feature || (k.point - out[i].point).squaredNorm() < tie * tie;
        });
        if (!seen) out[kept++] = out[i];
    }
    out.resize(kept);
}

}  // namespace

TrianglePoint closest_point_on_triangle(const Vec3& p, const Triangle& t) {
    const Vec3 &a = t.v[0], &b = t.v[1], &c = t.v[2];
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0.0 && d2 <= 0.0) return {a, FeatureKind::vertex, 0};

    const Vec3 bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0.0 && d4 <= d3) return {b, FeatureKind::vertex, 1};

    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return {a + d1 / (d1 - d3) * ab, FeatureKind::edge, 0};

    const Vec3 cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0.0 && d5 <= d6) return {c, FeatureKind::vertex, 2};

    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return {a + d2 / (d2 - d6) * ac, FeatureKind::edge, 2};

    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
        return {b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b), FeatureKind::edge, 1};

    const double denom = 1.0 / (va + vb + vc);
    return {a + ab * (vb * denom) + ac * (vc * denom), FeatureKind::face, 0};
}

MeshWall::MeshWall(int material_type, std::string label, std::span<const Triangle> triangles,
                   const MeshWallOptions& options)
    : Wall(material_type, std::move(label)) {
    if (triangles.empty()) throw std::invalid_argument("mesh wall '" + this->label() + "': no triangles");
    const double tolerance = options.weld_tolerance > 0.0
                                 ? options.weld_tolerance
                                 : kAutoWeld * bounding_box(triangles).diagonal().norm();
    if (!(tolerance > 0.0 && std::isfinite(tolerance)))
        throw std::invalid_argument("mesh wall '" + this->label() + "': zero extent or non-finite corners");
    weld(triangles, tolerance);
    build_edges(tolerance);
    classify(options.coplanar_angle);
    build_geometry();
    build_bins(options.bin_size);
}

void MeshWall::build_geometry() {
    geometry_.resize(faces_.size());
    for (int f = 0; f < num_faces(); ++f) {
        const Triangle t = triangle(f);
        geometry_[f] = {t, Vec3::Zero(), 0.0};
        if (degenerate(f)) continue;  // (its plane is never tested)
        const Vec3 n = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]).normalized();
        geometry_[f].normal = n;
        geometry_[f].offset = n.dot(t.v[0]);
    }
}

void MeshWall::weld(std::span<const Triangle> triangles, double tolerance) {
    VertexWelder welder(tolerance, vertices_);
    faces_.reserve(triangles.size());
    for (const Triangle& t : triangles)
        faces_.push_back({welder.find_or_add(t.v[0]), welder.find_or_add(t.v[1]), welder.find_or_add(t.v[2])});
}

void MeshWall::build_edges(double tolerance) {
    std::unordered_map<std::int64_t, int> edge_of_pair;  // key: lower vertex * nV + upper
    std::vector<std::vector<int>> edge_faces, vertex_faces(vertices_.size());
    face_edges_.assign(faces_.size(), {-1, -1, -1});
    for (int f = 0; f < num_faces(); ++f) {
        if (is_degenerate(triangle(f), tolerance)) continue;
        for (int i = 0; i < 3; ++i) {
            const int a = std::min(faces_[f][i], faces_[f][(i + 1) % 3]);
            const int b = std::max(faces_[f][i], faces_[f][(i + 1) % 3]);
            const auto [it, added] = edge_of_pair.try_emplace(std::int64_t{a} * num_vertices() + b, num_edges());
            if (added) {
                edges_.push_back({a, b});
                edge_faces.emplace_back();
            }
            face_edges_[f][i] = it->second;
            edge_faces[it->second].push_back(f);
            vertex_faces[faces_[f][i]].push_back(f);
        }
    }
    edge_faces_ = to_lists<Lists>(edge_faces);
    vertex_faces_ = to_lists<Lists>(vertex_faces);
}

void MeshWall::classify(double coplanar_angle) {
    const double flat_cos = std::cos(coplanar_angle);
    // Flat across edge e when the faces leave it in opposite directions within one plane; this
    // ignores how the faces are oriented and rejects a face folded back onto its neighbour.
    auto opposite_corner = [&](int f, int e) {
        for (int i = 0; i < 3; ++i)
            if (face_edges_[f][i] == e) return faces_[f][(i + 2) % 3];
        throw std::logic_error("face does not hold the edge");
    };
    auto flat_across = [&](int e, int f, int g) {
        const Vec3& a = vertices_[edges_[e][0]];
        const Vec3 u = (vertices_[edges_[e][1]] - a).normalized();
        auto away = [&](int face) {
            const Vec3 d = vertices_[opposite_corner(face, e)] - a;
            return Vec3((d - d.dot(u) * u).normalized());
        };
        return away(f).dot(away(g)) <= -flat_cos;
    };

    LowestUnionFind patches(num_faces());
    edge_active_.assign(edges_.size(), 1);
    vertex_active_.assign(vertices_.size(), 0);
    for (int e = 0; e < num_edges(); ++e) {
        const auto faces = edge_faces_.of(e);
        if (faces.size() == 2 && flat_across(e, faces[0], faces[1])) {
            edge_active_[e] = 0;
            patches.unite(faces[0], faces[1]);
        } else {
            vertex_active_[edges_[e][0]] = vertex_active_[edges_[e][1]] = 1;
        }
    }
    patch_.resize(faces_.size());
    for (int f = 0; f < num_faces(); ++f) patch_[f] = patches.root(f);
}

void MeshWall::build_bins(double bin_size) {
    Eigen::AlignedBox3d box;
    for (const Vec3& p : vertices_) box.extend(p);
    grid_origin_ = box.min();
    const Vec3 extent = box.sizes();

    int live = 0;
    double area = 0.0;
    for (int f = 0; f < num_faces(); ++f) {
        if (degenerate(f)) continue;
        const Triangle t = triangle(f);
        area += 0.5 * (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]).norm();
        ++live;
    }
    // By default a cell is about one triangle across; coarser if that would make many more
    // cells than faces (a long mesh of few big triangles).
    cell_ = bin_size > 0.0 ? bin_size : (live > 0 ? std::sqrt(area / live) : 0.0);
    if (!(cell_ > 0.0)) cell_ = std::max(extent.maxCoeff(), 1.0);
    const double max_cells = bin_size > 0.0 ? kMaxCells : 8.0 * live + 64.0;
    auto cells_along = [&](int a) { return std::max(1.0, std::ceil(extent[a] / cell_)); };
    while (cells_along(0) * cells_along(1) * cells_along(2) > max_cells) cell_ *= 1.25;
    for (int a = 0; a < 3; ++a) grid_dims_[a] = static_cast<int>(cells_along(a));

    // A face goes in each cell it may cross: within the cell's circumscribed sphere.
    const double reach = 0.5 * std::sqrt(3.0) * cell_ * (1.0 + 1e-9);
    std::vector<std::vector<int>> bins(static_cast<std::size_t>(grid_dims_[0]) * grid_dims_[1] * grid_dims_[2]);
    for (int f = 0; f < num_faces(); ++f) {
        if (degenerate(f)) continue;
        const Triangle t = triangle(f);
        const Vec3 lo = t.v[0].cwiseMin(t.v[1]).cwiseMin(t.v[2]);
        const Vec3 hi = t.v[0].cwiseMax(t.v[1]).cwiseMax(t.v[2]);
        std::array<int, 3> first, last;
        if (!cell_range(lo, hi, first, last)) continue;
        for (int k = first[2]; k <= last[2]; ++k)
            for (int j = first[1]; j <= last[1]; ++j)
                for (int i = first[0]; i <= last[0]; ++i) {
                    const Vec3 centre = grid_origin_ + cell_ * Vec3(i + 0.5, j + 0.5, k + 0.5);
                    if (distance2(f, centre) <= reach * reach) bins[cell_index(i, j, k)].push_back(f);
                }
    }
    bins_ = to_lists<Lists>(bins);
}

bool MeshWall::cell_range(const Vec3& lo, const Vec3& hi, std::array<int, 3>& first,
                          std::array<int, 3>& last) const {
    for (int a = 0; a < 3; ++a) {
        const double l = (lo[a] - grid_origin_[a]) / cell_, h = (hi[a] - grid_origin_[a]) / cell_;
        const double top = grid_dims_[a] - 1.0;
        if (!(h >= 0.0 && l <= grid_dims_[a])) return false;  // outside the grid (or NaN)
        // Beyond the grid the nearest cells hold whatever the box could reach.
        first[a] = static_cast<int>(std::clamp(std::floor(l), 0.0, top));
        last[a] = static_cast<int>(std::clamp(std::floor(h), 0.0, top));
    }
    return true;
}

Triangle MeshWall::triangle(int f) const {
    return {{vertices_[faces_[f][0]], vertices_[faces_[f][1]], vertices_[faces_[f][2]]}};
}

double MeshWall::distance2(int f, const Vec3& x) const {
    return (closest_point_on_triangle(x, geometry_[f].corners).point - x).squaredNorm();
}

Feature MeshWall::decode(int feature) const {
    if (feature < 0 || feature >= num_faces() + num_edges() + num_vertices())
        throw std::out_of_range("mesh wall '" + label() + "': no feature " + std::to_string(feature));
    if (feature < num_faces()) return {FeatureKind::face, feature};
    if (feature < num_faces() + num_edges()) return {FeatureKind::edge, feature - num_faces()};
    return {FeatureKind::vertex, feature - num_faces() - num_edges()};
}

void MeshWall::candidates(const Vec3& x, double range, std::vector<int>& out) const {
    std::array<int, 3> first, last;
    const Vec3 reach = Vec3::Constant(range);
    if (!cell_range(x - reach, x + reach, first, last)) return;
    const auto begin = static_cast<std::ptrdiff_t>(out.size());
    for (int k = first[2]; k <= last[2]; ++k)
        for (int j = first[1]; j <= last[1]; ++j)
            for (int i = first[0]; i <= last[0]; ++i) {
                const auto faces = bins_.of(cell_index(i, j, k));
                out.insert(out.end(), faces.begin(), faces.end());
            }
    // A face crossing several cells is listed once; cells are coarse, so test the distance.
    std::sort(out.begin() + begin, out.end());
    out.erase(std::unique(out.begin() + begin, out.end()), out.end());
    out.erase(std::remove_if(out.begin() + begin, out.end(),
                             [&](int f) { return !near_plane(f, x, range) || distance2(f, x) >= range * range; }),
              out.end());
}

void MeshWall::touches(const Vec3& x, double radius, std::span<const int> candidates,
                       std::vector<WallTouch>& out) const {
    const double tie = kSamePoint * radius;
    const std::size_t begin = out.size();
    for (int f : candidates) {
        if (degenerate(f)) continue;
        if (!near_plane(f, x, radius)) continue;
        const TrianglePoint hit = closest_point_on_triangle(x, geometry_[f].corners);
        if ((hit.point - x).squaredNorm() >= radius * radius) continue;
        int feature;
        if (resolve_feature(f, hit, x, tie * tie, feature)) out.push_back({feature, hit.point});
    }
    merge_coincident(out, begin, x, tie);
}

// A face's closest point on one of its edges or corners is a contact only if it is also the
// closest point of the other faces there (else the sphere is over a neighbour, which reports
// itself). Coplanar edges and flat corners are not features: their contacts are the patch's.
bool MeshWall::resolve_feature(int f, const TrianglePoint& hit, const Vec3& x, double tie2,
                               int& feature) const {
    const double d2 = (hit.point - x).squaredNorm();
    feature = face_feature(f);
    switch (hit.region) {
        case FeatureKind::face:
            return true;
        case FeatureKind::edge: {
            const int e = face_edges_[f][hit.local];
            if (edge_active(e)) feature = edge_feature(e);
            return no_neighbour_closer(edge_faces_.of(e), f, d2, x, tie2);
        }
        case FeatureKind::vertex: {
            const int v = faces_[f][hit.local];
            if (vertex_active(v)) feature = vertex_feature(v);
            return no_neighbour_closer(vertex_faces_.of(v), f, d2, x, tie2);
        }
    }
    return false;
}

// Closer by more than the tie margin: the margin makes "f defers to g" and "g defers to f"
// exclusive, so of two faces at one point (within round-off) at least one reports it.
bool MeshWall::no_neighbour_closer(std::span<const int> faces, int self, double d2, const Vec3& x,
                                   double tie2) const {
    return std::none_of(faces.begin(), faces.end(),
                        [&](int g) { return g != self && distance2(g, x) < d2 - tie2; });
}

namespace {

Vec3 ring_corner(double radius, double z, int k, int n) {
    const double angle = 2.0 * std::numbers::pi * (k % n) / n;  // k = n is exactly corner 0
    return {radius * std::cos(angle), radius * std::sin(angle), z};
}

// The band between two rings of n corners (radius_a at z_a below radius_b at z_b), one flat
// quadrilateral per step around, split along a diagonal; normals point away from the axis.
void add_band(std::vector<Triangle>& out, double radius_a, double z_a, double radius_b, double z_b, int n) {
    for (int k = 0; k < n; ++k) {
        const Vec3 a = ring_corner(radius_a, z_a, k, n), b = ring_corner(radius_a, z_a, k + 1, n);
        const Vec3 c = ring_corner(radius_b, z_b, k + 1, n), d = ring_corner(radius_b, z_b, k, n);
        out.push_back({{a, b, c}});
        out.push_back({{a, c, d}});
    }
}

}  // namespace

SiloMesh make_silo_mesh(double bin_radius, double bin_z_min, double bin_z_max, double outlet_radius,
                        double outlet_z, int facets_around) {
    if (facets_around < 3) throw std::invalid_argument("silo mesh: need at least 3 facets around");
    if (!(bin_radius > 0.0 && outlet_radius > 0.0 && outlet_radius < bin_radius))
        throw std::invalid_argument("silo mesh: need 0 < outlet radius < bin radius");
    if (!(outlet_z < bin_z_min && bin_z_min < bin_z_max))
        throw std::invalid_argument("silo mesh: need outlet z < bin bottom < bin top");
    SiloMesh mesh;
    add_band(mesh.bin, bin_radius, bin_z_min, bin_radius, bin_z_max, facets_around);
    add_band(mesh.hopper, outlet_radius, outlet_z, bin_radius, bin_z_min, facets_around);
    return mesh;
}

}  // namespace granary::dem
