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

#include "catalog/mesh_content.hpp"
#include "store/store.hpp"

namespace granary::server {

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
