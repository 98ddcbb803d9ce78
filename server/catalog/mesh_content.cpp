#include "catalog/mesh_content.hpp"

#include <stdexcept>

#include "common/sha256.hpp"
#include "silo/study_meshes.hpp"

namespace granary::server {

ServiceError mesh_too_large(const std::string& field, const MeshLimits& limits) {
    return {ErrorKind::payload_too_large, field,
            "a mesh may have at most " + std::to_string(limits.max_mesh_bytes) + " bytes (max_mesh_bytes)"};
}

MeshContent check_mesh(std::string bytes, const std::string& field, const MeshLimits& limits) {
    if (bytes.size() > limits.max_mesh_bytes) throw mesh_too_large(field, limits);
    if (bytes.empty()) throw bad_request(field, "an STL file is required (the body is empty)");
    MeshContent mesh;
    try {
        mesh.triangles = silo::parse_mesh(bytes, silo::MeshUnit::m, "file", {.max_triangles = limits.max_triangles})->size();
    } catch (const std::runtime_error& e) {   // general terms only (dem::parse_stl)
        throw bad_request(field, std::string("not a valid STL file: ") + e.what());
    }
    mesh.sha256 = sha256_hex(bytes);
    mesh.bytes = std::move(bytes);
    return mesh;
}

}  // namespace granary::server
