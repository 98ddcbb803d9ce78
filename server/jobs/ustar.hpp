#pragma once
// Uncompressed POSIX ustar archives (IEEE Std 1003.1-1988 "ustar" interchange format), written in
// memory: 512-byte headers with octal fields and a checksum, contents padded to 512 bytes, two
// zero blocks at the end. Enough to hand a folder of result files over in one body that `tar`,
// ParaView users' archivers and every tar library read.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace granary::server {

class UstarWriter {
public:
    static constexpr std::size_t kBlock = 512;

    // `name` relative, '/'-separated, no "..", at most 255 bytes (split into prefix and name at a
    // '/'), each part within its field; throws std::invalid_argument otherwise.
    void add_directory(const std::string& name, std::int64_t mtime_s);
    void add_file(const std::string& name, std::string_view content, std::int64_t mtime_s);
    // The archive, with its end-of-archive blocks; the writer is empty afterwards.
    std::string finish();

private:
    void header(const std::string& name, char type, std::uint64_t size, unsigned mode, std::int64_t mtime_s);
    std::string out_;
};

// The regular files of `dir` (recursively, sorted by path) as `top/relative/path`, with `top/`
// and its subfolders as directory entries. Throws std::runtime_error when a file cannot be read.
std::string ustar_of_directory(const std::filesystem::path& dir, const std::string& top);

}  // namespace granary::server
