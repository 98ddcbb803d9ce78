#include "dem/stl_reader.hpp"

#include <Eigen/Geometry>  // cross()
#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <locale>
#include <stdexcept>

namespace granary::dem {

namespace {

// Binary STL: an 80-byte header, a little-endian uint32 facet count, then per facet a normal
// and three corners (12 floats) and a 2-byte attribute.
constexpr std::size_t kHeaderBytes = 84;
constexpr std::size_t kFacetBytes = 50;

[[noreturn]] void fail(const std::string& name, const std::string& what) {
    throw std::runtime_error("STL " + name + ": " + what);
}

std::uint32_t read_u32_le(const char* p) {
    const auto byte = [p](int i) { return std::uint32_t{static_cast<unsigned char>(p[i])}; };
    return byte(0) | byte(1) << 8 | byte(2) << 16 | byte(3) << 24;
}

float read_f32_le(const char* p) { return std::bit_cast<float>(read_u32_le(p)); }

std::uint64_t announced_facets(std::string_view bytes) { return read_u32_le(bytes.data() + 80); }

bool binary_size_matches(std::string_view bytes) {
    return bytes.size() >= kHeaderBytes &&
           kHeaderBytes + kFacetBytes * announced_facets(bytes) == bytes.size();
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

bool iequals(std::string_view a, std::string_view b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](char x, char y) {
        return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
    });
}

// The size test comes first: a binary header may well begin with "solid". Real ASCII files are
// all text, while binary ones hold control bytes (at least the zero attribute bytes).
bool is_ascii(std::string_view bytes) {
    if (binary_size_matches(bytes)) return false;
    const auto first = std::find_if_not(bytes.begin(), bytes.end(), is_space);
    const std::string_view rest(first, bytes.end());
    const bool text = std::none_of(bytes.begin(), bytes.end(), [](char c) {
        const auto u = static_cast<unsigned char>(c);
        return (u < 0x20 && !is_space(c)) || u == 0x7f;
    });
    return rest.size() >= 5 && iequals(rest.substr(0, 5), "solid") && text;
}

// The facet count is content: errors state the mismatch, not the numbers.
std::vector<Triangle> parse_binary(std::string_view bytes, const std::string& name, const StlLimits& limits) {
    if (bytes.size() < kHeaderBytes)
        fail(name, "too short for a binary STL (under 84 bytes) and not ASCII (no leading 'solid')");
    const std::uint64_t n = announced_facets(bytes);
    const std::uint64_t expected = kHeaderBytes + kFacetBytes * n;
    if (bytes.size() < expected) fail(name, "truncated binary STL: shorter than its header's facet count needs");
    if (bytes.size() > expected) fail(name, "binary STL with trailing bytes after the facets its header counts");
    if (n > limits.max_triangles)
        fail(name, "more than " + std::to_string(limits.max_triangles) + " triangles");

    std::vector<Triangle> triangles(n);
    for (std::size_t i = 0; i < n; ++i) {
        const char* corners = bytes.data() + kHeaderBytes + kFacetBytes * i + 12;  // past the normal
        for (int c = 0; c < 3; ++c) {
            const char* p = corners + 12 * c;
            triangles[i].v[c] = Vec3(read_f32_le(p), read_f32_le(p + 4), read_f32_le(p + 8));
            if (!triangles[i].v[c].allFinite())
                fail(name, "facet " + std::to_string(i) + ": corner " + std::to_string(c) +
                               " is not finite (NaN or infinite)");
        }
    }
    return triangles;
}

// Walks the words of an ASCII STL, counting lines for error messages.
class AsciiCursor {
public:
    AsciiCursor(std::string_view text, const std::string& name) : text_(text), name_(name) {}

    // The next whitespace-separated word; empty at the end of the file.
    std::string_view word() {
        skip_space();
        const std::size_t start = pos_;
        while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
        return text_.substr(start, pos_ - start);
    }

    void expect(std::string_view keyword) {
        const std::string_view w = word();
        if (w.empty()) fail("truncated: expected '" + std::string(keyword) + "', found the end of the file");
        if (!iequals(w, keyword))
            fail("expected '" + std::string(keyword) + "'");
    }

    double number() {
        const std::string_view w = word();
        if (w.empty()) fail("truncated: expected a number, found the end of the file");
        const std::string_view digits = w.front() == '+' ? w.substr(1) : w;  // from_chars refuses '+'
        double value = 0.0;
        const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
        if (error != std::errc() || end != digits.data() + digits.size())
            fail("expected a number");
        return value;
    }

    void skip_line() {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    }

    bool at_end() {
        skip_space();
        return pos_ == text_.size();
    }

    // Errors inside a facet name it (index in file order, from 0); -1: outside facets.
    void set_facet(long index) { facet_ = index; }

    [[noreturn]] void fail(const std::string& what) const {
        const std::string where = facet_ >= 0 ? ", bad facet " + std::to_string(facet_) : "";
        throw std::runtime_error("STL " + name_ + ", line " + std::to_string(line_) + where + ": " + what);
    }

private:
    void skip_space() {
        for (; pos_ < text_.size() && is_space(text_[pos_]); ++pos_)
            if (text_[pos_] == '\n') ++line_;
    }

    std::string_view text_;
    const std::string& name_;
    std::size_t pos_ = 0;
    long line_ = 1;
    long facet_ = -1;
};

//   facet normal nx ny nz / outer loop / vertex x y z (three times) / endloop / endfacet
// ("facet" already read). The normal is ignored: the corners define the triangle.
Triangle read_facet(AsciiCursor& in, std::size_t index) {
    in.set_facet(static_cast<long>(index));
    in.expect("normal");
    for (int a = 0; a < 3; ++a) in.number();
    in.expect("outer");
    in.expect("loop");
    Triangle t;
    for (Vec3& corner : t.v) {
        in.expect("vertex");
        for (int a = 0; a < 3; ++a) corner[a] = in.number();
        if (!corner.allFinite()) in.fail("corner is not finite (NaN or infinite)");
    }
    in.expect("endloop");
    in.expect("endfacet");
    in.set_facet(-1);
    return t;
}

// One "solid name ... endsolid name" block; a file may hold several.
void read_solid(AsciiCursor& in, std::vector<Triangle>& triangles, const StlLimits& limits) {
    in.expect("solid");
    in.skip_line();  // the solid's name
    for (;;) {
        const std::string_view w = in.word();
        if (w.empty()) in.fail("truncated: missing 'endsolid'");
        if (iequals(w, "endsolid")) {
            in.skip_line();
            return;
        }
        if (!iequals(w, "facet")) in.fail("expected 'facet' or 'endsolid'");
        if (triangles.size() >= limits.max_triangles)
            in.fail("more than " + std::to_string(limits.max_triangles) + " triangles");
        triangles.push_back(read_facet(in, triangles.size()));
    }
}

std::vector<Triangle> parse_ascii(std::string_view text, const std::string& name, const StlLimits& limits) {
    AsciiCursor in(text, name);
    std::vector<Triangle> triangles;   // grows with the facets read: bounded by the byte length
    while (!in.at_end()) read_solid(in, triangles, limits);
    return triangles;
}

}  // namespace

std::vector<Triangle> parse_stl(std::string_view bytes, const std::string& name, const StlTransform& transform,
                                const StlLimits& limits) {
    if (!(std::isfinite(transform.scale) && transform.scale != 0.0 && transform.translate.allFinite()))
        fail(name, "the transform must have a finite non-zero scale and a finite translation");
    std::vector<Triangle> triangles =
        is_ascii(bytes) ? parse_ascii(bytes, name, limits) : parse_binary(bytes, name, limits);
    for (Triangle& t : triangles)
        for (Vec3& p : t.v) p = transform.scale * p + transform.translate;
    return triangles;
}

std::vector<Triangle> read_stl(const std::string& path, const StlTransform& transform) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail("file '" + path + "'", "cannot open");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) fail("file '" + path + "'", "read error");
    return parse_stl(bytes, "file '" + path + "'", transform);
}

void write_stl_ascii(const std::string& path, std::span<const Triangle> triangles,
                     const std::string& solid_name) {
    std::ofstream out(path);
    if (!out) fail("file '" + path + "'", "cannot open for writing");
    out.imbue(std::locale::classic());
    out.precision(std::numeric_limits<double>::max_digits10);  // doubles survive the round trip
    out << "solid " << solid_name << '\n';
    for (const Triangle& t : triangles) {
        const Vec3 n = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]);
        const Vec3 unit = n.norm() > 0.0 ? Vec3(n.normalized()) : Vec3::Zero();
        out << "  facet normal " << unit.x() << ' ' << unit.y() << ' ' << unit.z() << '\n'
            << "    outer loop\n";
        for (const Vec3& p : t.v) out << "      vertex " << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
        out << "    endloop\n  endfacet\n";
    }
    out << "endsolid " << solid_name << '\n';
    out.close();
    if (!out) fail("file '" + path + "'", "write error");
}

}  // namespace granary::dem
