#pragma once
// Wall meshes by content (schema/migrations/003_meshes.sql): STL bytes stored under their
// SHA-256, checked as STL before they are stored, served to workers by hash. A study names a
// mesh as {"sha256": ...}; inline content in a study request ({"stl_base64": ...}) is stored
// here and replaced by its reference before the study is parsed.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "store/store.hpp"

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

class MeshCatalog {
public:
    explicit MeshCatalog(Store& store) : store_(store) {}

    // POST /api/meshes: {"sha256", "size_bytes", "triangles", "created"}; stored once per hash.
    nlohmann::json upload(std::string bytes, const MeshLimits& limits);
    // Inside the caller's write transaction; true when the row is new.
    bool insert(const MeshContent& mesh);
    std::optional<std::string> content(const std::string& sha256);
    bool contains(const std::string& sha256);

private:
    Store& store_;
};

// A study request's text made ready to store: inline meshes taken out (to be inserted with the
// study) and replaced by references. `text` is the request's own text when it had none.
struct StudyWithMeshes {
    std::string text;
    std::vector<MeshContent> inline_meshes;
};
StudyWithMeshes take_inline_meshes(const std::string& study_text, const MeshLimits& limits);

// Every mesh reference of a study file must name a mesh the catalog has (or one of `arriving`):
// ServiceError bad_request naming the field otherwise, so such a study never becomes a job.
void check_mesh_references(Store& store, const std::string& study_text, const std::vector<MeshContent>& arriving);

}  // namespace granary::server
