#pragma once
// SHA-256 (FIPS 180-4) in plain C++: the content hash of study files, meshes, archives and
// checkpoints. Kept free of libcrypto so that local tools that read mesh files (the bench
// programs, through catalog/mesh_files.hpp) do not load it: mapped, it is about 3.4 MB of
// resident memory.
#include <cstddef>
#include <string>
#include <string_view>

namespace granary::server {

// 64 lowercase hex digits.
std::string sha256_hex(std::string_view data);

// Bytes as lowercase hex, two digits each.
std::string hex_of_bytes(const unsigned char* data, std::size_t size);

}  // namespace granary::server
