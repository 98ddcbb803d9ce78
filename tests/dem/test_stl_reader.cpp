#include "dem/stl_reader.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

namespace granary::dem {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
    const fs::path dir = fs::path(testing::TempDir()) / "granary_stl_tests";
    fs::create_directories(dir);
    return dir / name;
}

std::string write_file(const std::string& name, const std::string& bytes) {
    const fs::path path = scratch(name);
    std::ofstream(path, std::ios::binary) << bytes;
    return path.string();
}

void append_u32(std::string& out, std::uint32_t u) {
    for (int i = 0; i < 4; ++i) out += static_cast<char>((u >> (8 * i)) & 0xff);
}

// A binary STL of the given triangles (corners as floats), with the given 80-byte header text.
std::string binary_stl(const std::vector<Triangle>& triangles, const std::string& header) {
    std::string out = header;
    out.resize(80, ' ');
    append_u32(out, static_cast<std::uint32_t>(triangles.size()));
    for (const Triangle& t : triangles) {
        for (int i = 0; i < 3; ++i) append_u32(out, 0);  // normal, ignored
        for (const Vec3& p : t.v)
            for (int a = 0; a < 3; ++a) append_u32(out, std::bit_cast<std::uint32_t>(static_cast<float>(p[a])));
        out += std::string(2, '\0');  // attribute
    }
    return out;
}

const std::vector<Triangle> kTwo = {
    {{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}},
    {{Vec3(0.5, 0.25, -1.5), Vec3(2, 0.125, 3), Vec3(-4, 8, 0.75)}},  // exact in float
};

void expect_same(const std::vector<Triangle>& got, const std::vector<Triangle>& expected) {
    ASSERT_EQ(got.size(), expected.size());
    for (std::size_t i = 0; i < got.size(); ++i)
        for (int c = 0; c < 3; ++c) EXPECT_EQ(got[i].v[c], expected[i].v[c]) << "facet " << i << " corner " << c;
}

std::string error_of(const std::function<void()>& f) {
    try {
        f();
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "(no error)";
}

const char* kAscii =
    "solid two facets\n"
    "  facet normal 0 0 1\n"
    "    outer loop\n"
    "      vertex 0 0 0\n"
    "      vertex 1 0 0\n"
    "      vertex 0 1 0\n"
    "    endloop\n"
    "  endfacet\r\n"  // CRLF line ends are whitespace too
    "  FACET NORMAL 0 0 0\n"
    "    OUTER LOOP\n"
    "      VERTEX 5e-1 +0.25 -1.5E+00\n"
    "      VERTEX 2 0.125 3\n"
    "      VERTEX -4 8 0.75\n"
    "    ENDLOOP\n"
    "  ENDFACET\n"
    "endsolid two facets\n";

TEST(StlReader, ReadsAscii) {
    expect_same(read_stl(write_file("ascii.stl", kAscii)), kTwo);
}

TEST(StlReader, ReadsSeveralSolidsInOneAsciiFile) {
    const auto triangles = read_stl(write_file("two_solids.stl", std::string(kAscii) + kAscii));
    EXPECT_EQ(triangles.size(), 4u);
}

TEST(StlReader, ReadsBinaryEvenIfTheHeaderSaysSolid) {
    expect_same(read_stl(write_file("binary.stl", binary_stl(kTwo, "solid exported by some CAD"))), kTwo);
    expect_same(read_stl(write_file("binary2.stl", binary_stl(kTwo, "plain header"))), kTwo);
}

TEST(StlReader, ScalesAndTranslates) {
    const auto triangles = read_stl(write_file("mm.stl", kAscii), {.scale = 1e-3, .translate = Vec3(0, 0, 1)});
    ASSERT_EQ(triangles.size(), 2u);
    EXPECT_EQ(triangles[1].v[1], Vec3(2e-3, 0.125e-3, 1 + 3e-3));
}

TEST(StlReader, WriterRoundTripsExactly) {
    const SiloMesh silo = make_silo_mesh(0.075, 0.0, 0.2165, 0.0145, -0.086403, 96);
    const std::string path = scratch("hopper.stl").string();
    write_stl_ascii(path, silo.hopper, "hopper");
    expect_same(read_stl(path), silo.hopper);
}

TEST(StlReader, TruncatedBinaryNamesTheFile) {
    std::string bytes = binary_stl(kTwo, "solid header");
    bytes.resize(bytes.size() - 7);
    const std::string path = write_file("truncated.stl", bytes);
    const std::string message = error_of([&] { read_stl(path); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("truncated"), std::string::npos) << message;
}

TEST(StlReader, BinaryWithTrailingBytesIsAnError) {
    const std::string path = write_file("trailing.stl", binary_stl(kTwo, "header") + "xyz");
    EXPECT_NE(error_of([&] { read_stl(path); }).find("trailing"), std::string::npos);
}

TEST(StlReader, TruncatedAscii) {
    std::string text = kAscii;
    text.resize(text.find("endsolid"));
    EXPECT_NE(error_of([&] { read_stl(write_file("cut.stl", text)); }).find("truncated"), std::string::npos);
    text.resize(text.find("vertex 1 0 0"));
    const std::string message = error_of([&] { read_stl(write_file("cut2.stl", text)); });
    EXPECT_NE(message.find("truncated"), std::string::npos) << message;
}

TEST(StlReader, BadFacetNamesFacetAndLine) {
    std::string text = kAscii;
    text.erase(text.find("      VERTEX 2 0.125 3\n"), 23);  // facet 1 keeps two corners
    const std::string path = write_file("bad.stl", text);
    const std::string message = error_of([&] { read_stl(path); });
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("line 13"), std::string::npos) << message;
    EXPECT_NE(message.find("bad facet 1"), std::string::npos) << message;
    EXPECT_NE(message.find("expected 'vertex'"), std::string::npos) << message;
    EXPECT_EQ(message.find("ENDLOOP"), std::string::npos) << "quotes the file: " << message;
}

TEST(StlReader, NotANumber) {
    std::string text = kAscii;
    text.replace(text.find("vertex 1 0 0"), 12, "vertex 1 x 0");
    const std::string message = error_of([&] { read_stl(write_file("word.stl", text)); });
    EXPECT_NE(message.find("expected a number"), std::string::npos) << message;
    EXPECT_EQ(message.find("'x'"), std::string::npos) << "quotes the file: " << message;
}

TEST(StlReader, NonFiniteCornersAreErrors) {
    std::string text = kAscii;
    text.replace(text.find("vertex 1 0 0"), 12, "vertex 1 nan 0");
    EXPECT_NE(error_of([&] { read_stl(write_file("nan.stl", text)); }).find("not finite"), std::string::npos);

    auto triangles = kTwo;
    triangles[1].v[2].x() = std::numeric_limits<double>::quiet_NaN();
    const std::string message = error_of([&] { read_stl(write_file("nan_bin.stl", binary_stl(triangles, "x"))); });
    EXPECT_NE(message.find("facet 1: corner 2 is not finite"), std::string::npos) << message;
}

TEST(StlReader, UnreadableOrEmptyFiles) {
    EXPECT_NE(error_of([] { read_stl("/nonexistent/part.stl"); }).find("cannot open"), std::string::npos);
    EXPECT_NE(error_of([] { read_stl(write_file("empty.stl", "")); }).find("too short"), std::string::npos);
    // An ASCII file without facets is a valid empty solid.
    EXPECT_TRUE(read_stl(write_file("no_facets.stl", "solid nothing\nendsolid nothing\n")).empty());
}

// The message may reach whoever sent the bytes: it says what is wrong, never what the bytes hold
// (no words of the text, no facet count from the header, no sizes).
TEST(StlReader, ParseErrorsQuoteNoContent) {
    std::string shadow = "solid x\nroot:$6$secretsalt$hash:19000:0:99999:7:::\n";
    std::string message = error_of([&] { parse_stl(shadow, "upload"); });
    EXPECT_EQ(message.rfind("STL upload, line 2: ", 0), 0u) << message;
    EXPECT_EQ(message.find("root"), std::string::npos) << message;

    std::string bytes = binary_stl(kTwo, "header");
    bytes[80] = '\x39';   // announces 0x39 = 57 facets
    message = error_of([&] { parse_stl(bytes, "upload"); });
    EXPECT_NE(message.find("truncated"), std::string::npos) << message;
    for (const std::string& number : {std::string("57"), std::string("2934"), std::to_string(bytes.size())})
        EXPECT_EQ(message.find(number), std::string::npos) << number << " in " << message;
}

TEST(StlReader, RefusesMoreTrianglesThanTheLimitBeforeAllocating) {
    const StlLimits one{.max_triangles = 1};
    EXPECT_NE(error_of([&] { parse_stl(binary_stl(kTwo, "h"), "upload", {}, one); }).find("more than 1 triangles"),
              std::string::npos);
    EXPECT_NE(error_of([&] { parse_stl(kAscii, "upload", {}, one); }).find("more than 1 triangles"), std::string::npos);
    EXPECT_EQ(parse_stl(kAscii, "upload", {}, StlLimits{.max_triangles = 2}).size(), 2u);
}

}  // namespace
}  // namespace granary::dem
