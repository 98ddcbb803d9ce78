#pragma once
// STL files, the triangle soup CAD tools export: reading ASCII and binary, writing ASCII (so
// bench/ can hand LIGGGHTS the very geometry Granary uses).
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dem/mesh_wall.hpp"
#include "dem/vec3.hpp"

namespace granary::dem {

// Applied to every corner read: x -> scale * x + translate (scale 1e-3 reads a file in mm).
struct StlTransform {
    double scale = 1.0;
    Vec3 translate = Vec3::Zero();
};

// Bounds on what a parse may allocate; checked against the byte length before allocating.
struct StlLimits {
    std::size_t max_triangles = 2'000'000;   // about 72 MB of corners in the engine
};

// Parses the bytes of an ASCII or binary STL. It is binary when its size is 84 + 50 n bytes for
// the n facets its header announces (binary headers may begin with "solid" too), ASCII when it
// begins with "solid" and holds only text. Facet normals are ignored (the corners define the
// triangle). Throws std::runtime_error: "STL <name>: " and what is wrong in general terms
// (truncated, trailing bytes, a malformed facet with its line, a non-finite corner, too many
// triangles), never a piece of the content, so that the message may be shown to whoever sent
// the bytes. `name` is what the message calls them.
std::vector<Triangle> parse_stl(std::string_view bytes, const std::string& name,
                                const StlTransform& transform = {}, const StlLimits& limits = {});
// The same on a file, for trusted local programs only (bench tools, the client reading the
// user's own study file): it opens whatever the path names.
std::vector<Triangle> read_stl(const std::string& path, const StlTransform& transform = {});

// ASCII STL with exact (round-trip) coordinates and right-hand-rule unit normals.
void write_stl_ascii(const std::string& path, std::span<const Triangle> triangles,
                     const std::string& solid_name = "granary");

}  // namespace granary::dem
