#pragma once
// SHA-256 (FIPS 180-4) in plain C++: the content hash of study files, meshes, archives and
// checkpoints. Kept free of libcrypto so that local tools that read mesh files (the bench
// programs, through catalog/mesh_files.hpp) do not load it: mapped, it is about 3.4 MB of
// resident memory.
#include <array>
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>

namespace granary::server {

// Incremental: the digest of everything given to update(), in order.
class Sha256 {
public:
    Sha256();
    Sha256& update(std::string_view data);
    std::string hex() const;  // 64 lowercase hex digits (update() may go on after)

private:
    std::array<std::uint32_t, 8> state_;
    unsigned char buffer_[64] = {};  // the open block
    std::size_t buffered_ = 0;
    std::uint64_t length_ = 0;       // bytes so far
};

// 64 lowercase hex digits.
std::string sha256_hex(std::string_view data);

// A file's SHA-256 and size, read in chunks of 1 MiB (a checkpoint is never held whole).
struct FileDigest {
    std::string sha256;
    std::uint64_t size_bytes = 0;
};
FileDigest sha256_of_file(const std::string& path);
// The same for what is left of an open stream (read to its end).
FileDigest sha256_of_stream(std::istream& in);

// Bytes as lowercase hex, two digits each.
std::string hex_of_bytes(const unsigned char* data, std::size_t size);

}  // namespace granary::server
