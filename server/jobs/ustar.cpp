#include "jobs/ustar.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <vector>

namespace granary::server {

namespace fs = std::filesystem;

namespace {

// An octal number in a field of `width` bytes: width - 1 digits, zero-padded, then NUL.
void put_octal(char* field, std::size_t width, std::uint64_t value, const char* what) {
    std::string digits(width - 1, '0');
    for (std::size_t i = width - 1; i-- > 0 && value;) {
        digits[i] = static_cast<char>('0' + (value & 7));
        value >>= 3;
    }
    if (value) throw std::invalid_argument(std::string("ustar: ") + what + " does not fit its header field");
    std::memcpy(field, digits.data(), width - 1);
    field[width - 1] = '\0';
}

void check_name(const std::string& name) {
    if (name.empty() || name.front() == '/')
        throw std::invalid_argument("ustar: entry name '" + name + "' must be relative and non-empty");
    std::size_t start = 0;
    while (start <= name.size()) {
        std::size_t slash = name.find('/', start);
        std::string part = name.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
        if (part == "..") throw std::invalid_argument("ustar: entry name '" + name + "' must not contain '..'");
        if (slash == std::string::npos) break;
        start = slash + 1;
    }
    if (name.find('\0') != std::string::npos) throw std::invalid_argument("ustar: entry name contains NUL");
}

}  // namespace

void UstarWriter::header(const std::string& name, char type, std::uint64_t size, unsigned mode, std::int64_t mtime_s) {
    check_name(name);
    // A name over 100 bytes goes into prefix (155) + '/' + name (100), split at a '/'.
    std::string prefix, rest = name;
    if (name.size() > 100) {
        // The last '/' that leaves a prefix of at most 155 bytes; an earlier one only lengthens the rest.
        std::size_t cut = name.rfind('/', 155);
        if (cut == std::string::npos || cut == 0 || name.size() - cut - 1 > 100)
            throw std::invalid_argument("ustar: entry name '" + name + "' is too long (at most 155 + 100 bytes)");
        prefix = name.substr(0, cut);
        rest = name.substr(cut + 1);
    }
    char h[kBlock] = {};
    std::memcpy(h + 0, rest.data(), rest.size());
    put_octal(h + 100, 8, mode, "mode");
    put_octal(h + 108, 8, 0, "uid");
    put_octal(h + 116, 8, 0, "gid");
    put_octal(h + 124, 12, size, "size");
    put_octal(h + 136, 12, static_cast<std::uint64_t>(std::max<std::int64_t>(0, mtime_s)), "mtime");
    h[156] = type;
    std::memcpy(h + 257, "ustar", 6);   // magic "ustar\0"
    std::memcpy(h + 263, "00", 2);      // version
    std::memcpy(h + 265, "granary", 7); // uname
    std::memcpy(h + 297, "granary", 7); // gname
    put_octal(h + 329, 8, 0, "devmajor");
    put_octal(h + 337, 8, 0, "devminor");
    std::memcpy(h + 345, prefix.data(), prefix.size());
    // The checksum: the unsigned sum of the header's bytes with its own field taken as spaces,
    // written as six octal digits, NUL, space.
    std::memset(h + 148, ' ', 8);
    unsigned sum = 0;
    for (unsigned char c : h) sum += c;
    put_octal(h + 148, 7, sum, "checksum");
    h[155] = ' ';
    out_.append(h, kBlock);
}

void UstarWriter::add_directory(const std::string& name, std::int64_t mtime_s) {
    header(name.back() == '/' ? name : name + "/", '5', 0, 0755, mtime_s);
}

void UstarWriter::add_file(const std::string& name, std::string_view content, std::int64_t mtime_s) {
    header(name, '0', content.size(), 0644, mtime_s);
    out_.append(content.data(), content.size());
    out_.append((kBlock - content.size() % kBlock) % kBlock, '\0');
}

std::string UstarWriter::finish() {
    out_.append(2 * kBlock, '\0');
    std::string archive = std::move(out_);
    out_.clear();
    return archive;
}

std::string ustar_of_directory(const fs::path& dir, const std::string& top) {
    std::vector<fs::path> files, folders;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
        if (entry.is_directory()) folders.push_back(fs::relative(entry.path(), dir));
        else if (entry.is_regular_file()) files.push_back(fs::relative(entry.path(), dir));
    }
    std::sort(files.begin(), files.end());
    std::sort(folders.begin(), folders.end());
    const auto mtime = static_cast<std::int64_t>(
        std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count());
    UstarWriter tar;
    tar.add_directory(top, mtime);
    for (const auto& f : folders) tar.add_directory(top + "/" + f.generic_string(), mtime);
    for (const auto& f : files) {
        std::ifstream in(dir / f, std::ios::binary);
        std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        if (!in.good() && !in.eof()) throw std::runtime_error("cannot read " + (dir / f).string());
        tar.add_file(top + "/" + f.generic_string(), content, mtime);
    }
    return tar.finish();
}

}  // namespace granary::server
