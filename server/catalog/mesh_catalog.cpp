#include "catalog/mesh_catalog.hpp"

#include <stdexcept>

#include "store/clock.hpp"
#include "common/errors.hpp"
#include "silo/study_meshes.hpp"

namespace granary::server {

using nlohmann::json;

namespace {

int base64_value(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

// Standard base64 with padding (RFC 4648 section 4), nothing else: no line breaks, no spaces.
std::string decode_base64(const std::string& text, const std::string& field, const MeshLimits& limits) {
    if (text.size() % 4 != 0) throw bad_request(field, "base64 length must be a multiple of 4");
    if (text.size() / 4 * 3 > limits.max_mesh_bytes + 2) throw mesh_too_large(field, limits);   // before allocating
    std::string out;
    out.reserve(text.size() / 4 * 3);
    for (std::size_t i = 0; i < text.size(); i += 4) {
        const bool last = i + 4 == text.size();
        const int pad = !last || text[i + 3] != '=' ? 0 : text[i + 2] == '=' ? 2 : 1;
        int v[4];
        for (int k = 0; k < 4; ++k) {
            v[k] = k >= 4 - pad ? 0 : base64_value(text[i + k]);
            if (v[k] < 0) throw bad_request(field, "not base64 (characters A-Z a-z 0-9 + / and = padding only)");
        }
        const unsigned triple = v[0] << 18 | v[1] << 12 | v[2] << 6 | v[3];
        out.push_back(static_cast<char>(triple >> 16));
        if (pad < 2) out.push_back(static_cast<char>(triple >> 8 & 0xff));
        if (pad < 1) out.push_back(static_cast<char>(triple & 0xff));
    }
    return out;
}

}  // namespace

bool MeshCatalog::insert(const MeshContent& mesh) {
    store_
        .prepare("INSERT OR IGNORE INTO meshes (sha256, content, size_bytes, triangles, uploaded_at)"
                 " VALUES (?, ?, ?, ?, ?)")
        .bind(mesh.sha256, Blob{mesh.bytes}, mesh.bytes.size(), mesh.triangles, now_unix())
        .run();
    return store_.changes() > 0;
}

json MeshCatalog::upload(std::string bytes, const MeshLimits& limits) {
    MeshContent mesh = check_mesh(std::move(bytes), "body", limits);
    const bool created = store_.write([&] { return insert(mesh); });
    return {{"sha256", mesh.sha256}, {"size_bytes", mesh.bytes.size()}, {"triangles", mesh.triangles},
            {"created", created}};
}

std::optional<std::string> MeshCatalog::content(const std::string& sha256) {
    Statement s = store_.prepare("SELECT content FROM meshes WHERE sha256 = ?");
    s.bind(sha256);
    if (!s.step()) return std::nullopt;
    return s.blob(0);
}

bool MeshCatalog::contains(const std::string& sha256) {
    Statement s = store_.prepare("SELECT 1 FROM meshes WHERE sha256 = ?");
    s.bind(sha256);
    return s.step();
}

StudyWithMeshes take_inline_meshes(const std::string& study_text, const MeshLimits& limits) {
    StudyWithMeshes out{study_text, {}};
    json file = json::parse(study_text, nullptr, false);
    if (file.is_discarded()) return out;   // parse_study_text names the syntax error
    silo::for_each_mesh_field(file, [&](json& value, const std::string& at) {
        if (!value.is_object() || !value.contains("stl_base64")) return;
        json ref = json::object();
        for (const auto& [key, v] : value.items()) {
            if (key == "stl_base64") {
                if (!v.is_string()) throw bad_request(at + "/stl_base64", "must be a base64 string");
                MeshContent mesh =
                    check_mesh(decode_base64(v.get<std::string>(), at + "/stl_base64", limits), at + "/stl_base64", limits);
                ref["sha256"] = mesh.sha256;
                out.inline_meshes.push_back(std::move(mesh));
            } else if (key == "unit") {
                ref["unit"] = v;   // checked by parse_study
            } else {
                throw bad_request(at + "/" + key, "unknown field (inline mesh content has stl_base64 and unit)");
            }
        }
        value = std::move(ref);
    });
    if (!out.inline_meshes.empty()) out.text = file.dump(2) + "\n";
    return out;
}

void check_mesh_references(Store& store, const std::string& study_text, const std::vector<MeshContent>& arriving) {
    json file = json::parse(study_text, nullptr, false);
    if (file.is_discarded()) return;
    MeshCatalog catalog(store);
    silo::for_each_mesh_field(file, [&](json& value, const std::string& at) {
        if (!value.is_object() || !value.contains("sha256") || !value["sha256"].is_string()) return;
        const std::string sha = value["sha256"].get<std::string>();
        for (const MeshContent& m : arriving)
            if (m.sha256 == sha) return;
        if (!catalog.contains(sha))
            throw bad_request(at + "/sha256", "no mesh with this SHA-256 here; upload it first (POST /api/meshes)");
    });
}

}  // namespace granary::server
