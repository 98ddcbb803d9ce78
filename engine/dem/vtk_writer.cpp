#include "dem/vtk_writer.hpp"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <locale>
#include <numeric>
#include <stdexcept>

namespace granary::dem {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
    throw std::runtime_error("VTK file '" + path + "': " + what);
}

std::ofstream open_output(const std::string& path) {
    std::ofstream out(path);
    if (!out) fail(path, "cannot open for writing");
    out.imbue(std::locale::classic());
    out.precision(std::numeric_limits<double>::max_digits10);  // doubles survive the round trip
    return out;
}

void finish(std::ofstream& out, const std::string& path) {
    out.close();
    if (!out) fail(path, "write error");
}

template <class T>
struct VtkType;
template <>
struct VtkType<double> {
    static constexpr const char* name = "Float64";
    static constexpr int components = 1;
};
template <>
struct VtkType<Vec3> {
    static constexpr const char* name = "Float64";
    static constexpr int components = 3;
};
template <>
struct VtkType<int> {
    static constexpr const char* name = "Int32";
    static constexpr int components = 1;
};
template <>
struct VtkType<std::int64_t> {
    static constexpr const char* name = "Int64";
    static constexpr int components = 1;
};

template <class T>
void put(std::ostream& out, const T& value) {
    out << value;
}
void put(std::ostream& out, const Vec3& v) { out << v.x() << ' ' << v.y() << ' ' << v.z(); }

template <class T>
void data_array(std::ostream& out, const char* name, const std::vector<T>& values) {
    out << "        <DataArray type=\"" << VtkType<T>::name << "\" Name=\"" << name
        << "\" NumberOfComponents=\"" << VtkType<T>::components << "\" format=\"ascii\">\n";
    for (const T& v : values) {
        out << "          ";
        put(out, v);
        out << '\n';
    }
    out << "        </DataArray>\n";
}

// One PolyData piece whose cells each join `corners` consecutive points: vertices (1) or
// polygons (3). `write_data` adds the PointData / CellData sections.
template <class WriteData>
void write_polydata(const std::string& path, const std::vector<Vec3>& points, int corners,
                    WriteData&& write_data) {
    const std::size_t cells = points.size() / corners;
    const char* cell_tag = corners == 1 ? "Verts" : "Polys";
    std::vector<std::int64_t> connectivity(points.size()), offsets(cells);
    std::iota(connectivity.begin(), connectivity.end(), std::int64_t{0});
    for (std::size_t k = 0; k < cells; ++k) offsets[k] = static_cast<std::int64_t>(corners * (k + 1));

    std::ofstream out = open_output(path);
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
        << "  <PolyData>\n"
        << "    <Piece NumberOfPoints=\"" << points.size() << "\" NumberOfVerts=\""
        << (corners == 1 ? cells : 0) << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\""
        << (corners == 3 ? cells : 0) << "\">\n";
    write_data(out);
    out << "      <Points>\n";
    data_array(out, "position", points);
    out << "      </Points>\n      <" << cell_tag << ">\n";
    data_array(out, "connectivity", connectivity);
    data_array(out, "offsets", offsets);
    out << "      </" << cell_tag << ">\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    finish(out, path);
}

std::string xml_escape(const std::string& text) {
    std::string out;
    for (char c : text) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&apos;"; break;
            default: out += c;
        }
    }
    return out;
}

}  // namespace

void write_particles_vtp(const std::string& path, const ParticleStore& particles) {
    write_polydata(path, particles.position, 1, [&](std::ostream& out) {
        out << "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
        data_array(out, "id", particles.id);
        data_array(out, "type", particles.type);
        data_array(out, "radius", particles.radius);
        data_array(out, "clump", particles.clump);   // -1: a free sphere; else the clump of a member
        data_array(out, "velocity", particles.velocity);
        data_array(out, "angular_velocity", particles.angular_velocity);
        data_array(out, "force", particles.force);
        out << "      </PointData>\n";
    });
}

void write_triangles_vtp(const std::string& path, std::span<const Triangle> triangles) {
    std::vector<Vec3> points;
    points.reserve(3 * triangles.size());
    for (const Triangle& t : triangles) points.insert(points.end(), t.v.begin(), t.v.end());
    std::vector<int> face(triangles.size());
    std::iota(face.begin(), face.end(), 0);
    write_polydata(path, points, 3, [&](std::ostream& out) {
        out << "      <CellData Scalars=\"face\">\n";
        data_array(out, "face", face);
        out << "      </CellData>\n";
    });
}

void write_pvd(const std::string& path, std::span<const PvdEntry> entries) {
    // Written aside and renamed: a reader (ParaView during the run) never sees half a file.
    const std::string partial = path + ".partial";
    std::ofstream out = open_output(partial);
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        << "  <Collection>\n";
    for (const PvdEntry& e : entries)
        out << "    <DataSet timestep=\"" << e.time << "\" group=\"\" part=\"" << e.part << "\" file=\""
            << xml_escape(e.file) << "\"/>\n";
    out << "  </Collection>\n</VTKFile>\n";
    finish(out, partial);
    std::error_code error;
    std::filesystem::rename(partial, path, error);
    if (error) fail(path, "cannot replace: " + error.message());
}

void PvdSeries::add(double time, std::string file, int part) {
    entries_.push_back({time, std::move(file), part});
    write_pvd(path_, entries_);
}

}  // namespace granary::dem
