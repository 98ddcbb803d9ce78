#include "dem/vtk_writer.hpp"

#include <gtest/gtest.h>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

namespace granary::dem {
namespace {

namespace fs = std::filesystem;

std::string scratch(const std::string& name) {
    const fs::path dir = fs::path(testing::TempDir()) / "granary_vtk_tests";
    fs::create_directories(dir);
    return (dir / name).string();
}

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// Just enough XML: tags must nest and close in order (declarations skipped).
bool tags_balanced(const std::string& xml) {
    static const std::regex tag(R"(<(/?)([A-Za-z][A-Za-z0-9]*)[^>]*?(/?)>)");
    std::vector<std::string> open;
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), tag); it != std::sregex_iterator(); ++it) {
        const auto& m = *it;
        if (m[3].length() > 0) continue;  // <tag/>
        if (m[1].length() == 0) {
            open.push_back(m[2]);
        } else {
            if (open.empty() || open.back() != m[2]) return false;
            open.pop_back();
        }
    }
    return open.empty();
}

std::string attribute(const std::string& xml, const std::string& tag, const std::string& name) {
    std::smatch m;
    const std::regex pattern("<" + tag + "\\b[^>]*\\b" + name + "=\"([^\"]*)\"");
    return std::regex_search(xml, m, pattern) ? m[1].str() : "(missing)";
}

// The numbers of the DataArray with this Name, parsed exactly.
std::vector<double> array(const std::string& xml, const std::string& name) {
    const auto head = xml.find("Name=\"" + name + "\"");
    if (head == std::string::npos) return {};
    const auto begin = xml.find('>', head) + 1, end = xml.find("</DataArray>", begin);
    std::vector<double> values;
    std::istringstream words(xml.substr(begin, end - begin));
    for (std::string w; words >> w;) {
        double v = 0;
        std::from_chars(w.data(), w.data() + w.size(), v);
        values.push_back(v);
    }
    return values;
}

std::vector<double> flatten(const std::vector<Vec3>& vs) {
    std::vector<double> out;
    for (const Vec3& v : vs) out.insert(out.end(), {v.x(), v.y(), v.z()});
    return out;
}

template <class T>
std::vector<double> as_doubles(const std::vector<T>& vs) {
    return std::vector<double>(vs.begin(), vs.end());
}

TEST(VtkWriter, ParticlesRoundTrip) {
    ParticleStore p;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    auto random_vec = [&] { return Vec3(u(rng), u(rng) * 1e-7, u(rng) * 1e5); };
    for (int i = 0; i < 5; ++i) {
        p.add(random_vec(), random_vec(), 1e-3 * (1 + u(rng)), i % 2, 1348.0);
        p.angular_velocity.back() = random_vec();
        p.force.back() = random_vec();
    }
    p.position[0] = Vec3(0.1, 1.0 / 3.0, -2.5e-7);
    p.id[3] = 123456789012345;

    const std::string path = scratch("particles.vtp");
    write_particles_vtp(path, p);
    const std::string xml = read_text(path);
    EXPECT_TRUE(tags_balanced(xml));
    EXPECT_EQ(attribute(xml, "VTKFile", "type"), "PolyData");
    EXPECT_EQ(attribute(xml, "Piece", "NumberOfPoints"), "5");
    EXPECT_EQ(attribute(xml, "Piece", "NumberOfVerts"), "5");
    EXPECT_EQ(array(xml, "position"), flatten(p.position));
    EXPECT_EQ(array(xml, "velocity"), flatten(p.velocity));
    EXPECT_EQ(array(xml, "angular_velocity"), flatten(p.angular_velocity));
    EXPECT_EQ(array(xml, "force"), flatten(p.force));
    EXPECT_EQ(array(xml, "radius"), p.radius);
    EXPECT_EQ(array(xml, "type"), as_doubles(p.type));
    EXPECT_EQ(array(xml, "id"), as_doubles(p.id));
    EXPECT_EQ(array(xml, "connectivity"), (std::vector<double>{0, 1, 2, 3, 4}));
    EXPECT_EQ(array(xml, "offsets"), (std::vector<double>{1, 2, 3, 4, 5}));
}

TEST(VtkWriter, NoParticlesIsStillAValidFile) {
    const std::string path = scratch("empty.vtp");
    write_particles_vtp(path, ParticleStore{});
    const std::string xml = read_text(path);
    EXPECT_TRUE(tags_balanced(xml));
    EXPECT_EQ(attribute(xml, "Piece", "NumberOfPoints"), "0");
}

TEST(VtkWriter, TrianglesRoundTrip) {
    const std::vector<Triangle> triangles = {
        {{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}},
        {{Vec3(0.1, 0.2, 0.3), Vec3(1.0 / 7.0, -2e-9, 5), Vec3(6, 7, 8)}},
    };
    const std::string path = scratch("walls.vtp");
    write_triangles_vtp(path, triangles);
    const std::string xml = read_text(path);
    EXPECT_TRUE(tags_balanced(xml));
    EXPECT_EQ(attribute(xml, "Piece", "NumberOfPoints"), "6");
    EXPECT_EQ(attribute(xml, "Piece", "NumberOfPolys"), "2");
    std::vector<Vec3> corners;
    for (const Triangle& t : triangles) corners.insert(corners.end(), t.v.begin(), t.v.end());
    EXPECT_EQ(array(xml, "position"), flatten(corners));
    EXPECT_EQ(array(xml, "connectivity"), (std::vector<double>{0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(array(xml, "offsets"), (std::vector<double>{3, 6}));
    EXPECT_EQ(array(xml, "face"), (std::vector<double>{0, 1}));
}

TEST(VtkWriter, PvdSeriesIndexesEveryFrame) {
    const std::string path = scratch("run.pvd");
    PvdSeries series(path);
    series.add(0.0, "particles_0.vtp");
    series.add(1e-3 / 3.0, "particles_1.vtp");
    series.add(1e-3 / 3.0, "walls & bins.vtp", 1);
    const std::string xml = read_text(path);
    EXPECT_TRUE(tags_balanced(xml));
    EXPECT_EQ(attribute(xml, "VTKFile", "type"), "Collection");

    static const std::regex dataset(R"re(<DataSet timestep="([^"]*)" group="" part="(\d+)" file="([^"]*)"/>)re");
    std::vector<std::smatch> rows;
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), dataset); it != std::sregex_iterator(); ++it)
        rows.push_back(*it);
    ASSERT_EQ(rows.size(), 3u);
    EXPECT_EQ(std::stod(rows[1][1]), 1e-3 / 3.0);
    EXPECT_EQ(rows[2][2], "1");
    EXPECT_EQ(rows[2][3], "walls &amp; bins.vtp");
    EXPECT_FALSE(fs::exists(path + ".partial"));
}

TEST(VtkWriter, UnwritablePathNamesTheFile) {
    try {
        write_triangles_vtp("/nonexistent/dir/walls.vtp", {});
        FAIL() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/walls.vtp"), std::string::npos);
    }
}

}  // namespace
}  // namespace granary::dem
