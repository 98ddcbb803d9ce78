#pragma once
// An STL file checked as a wall mesh and named by its SHA-256: what the mesh catalog stores and
// what a local tool reads from the user's files (catalog/mesh_files.hpp). Built into its own
// library (granary_mesh_files) with neither SQLite nor libcrypto, so the bench programs can
// read mesh files without the service.
#include <cstddef>
#include <string>

#include "common/errors.hpp"

namespace granary::server {

struct MeshLimits {
    std::size_t max_mesh_bytes = 16 << 20;   // one STL file (binary: about 335 000 triangles)
    std::size_t max_triangles = 1'000'000;
};

// An STL file that passed the checks, ready to be stored.
struct MeshContent {
    std::string sha256;
    std::string bytes;
    std::size_t triangles = 0;
};

// Checks bytes as an STL file: within the limits, parsable, with triangles. Throws ServiceError
// naming `field` (payload_too_large or bad_request), with a reason that never quotes the bytes.
MeshContent check_mesh(std::string bytes, const std::string& field, const MeshLimits& limits);

// The refusal of a mesh over limits.max_mesh_bytes (payload_too_large).
ServiceError mesh_too_large(const std::string& field, const MeshLimits& limits);

}  // namespace granary::server
