// Writes the silo of a case (default: the thesis rig) as ASCII STL meshes for LIGGGHTS and Granary:
//   OUTDIR/bin.stl     the cylindrical bin, `facets` flat facets around (default 96)
//   OUTDIR/hopper.stl  the 35 degree cone down to the outlet
//   OUTDIR/outlet.stl  a flat disc (fan of triangles) at the outlet plane, slightly wider than the
//                      outlet, for LIGGGHTS' fix massflow/mesh (not a wall)
// and prints the geometry as JSON (radii, heights, outlet z) so scripts need not recompute it.
//
// usage: write_silo_stl OUTDIR [STUDY.json [--case NAME | --index K]] [--facets N]
//                              [--set /json/pointer=value ...]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "dem/mesh_wall.hpp"
#include "dem/stl_reader.hpp"
#include "silo/silo_model.hpp"
#include "silo/study.hpp"
#include "command_line.hpp"
#include "study_loading.hpp"

using granary::dem::Triangle;
using granary::dem::Vec3;

int main(int argc, char** argv) {
    std::string outdir, study_path, case_name;
    int index = -1, facets = 96;
    std::vector<std::string> sets;
    CLI::App app("Writes the silo of a case (default: the thesis rig) as ASCII STL meshes and prints its geometry.");
    granary::cli::apply_conventions(app, "write_silo_stl");
    app.add_option("OUTDIR", outdir, "where bin.stl, hopper.stl and outlet.stl go")->required()->type_name("");
    app.add_option("STUDY", study_path, "a study file (default: the thesis rig)")->type_name("");
    auto* case_option = app.add_option("--case", case_name, "the case by name")->type_name("NAME");
    granary::cli::add_integer(app, "--index", index, 0, std::numeric_limits<int>::max(),
                              "the case by index (default: the first)", "K")
        ->excludes(case_option);
    granary::cli::add_integer(app, "--facets", facets, 3, 100000, "flat facets around the bin");
    granary::bench::add_set_option(app, sets);
    if (auto code = granary::cli::parse_main(app, argc, argv)) return *code;

    granary::silo::SiloGeometry g;  // the thesis rig
    std::string name = "thesis";
    try {
        if (!study_path.empty()) {
            const granary::silo::Study st = granary::bench::load_study(study_path, sets);
            const granary::silo::SiloCase* c = &granary::bench::pick_case(st, case_name, -1, index);
            g = c->geometry;
            name = c->name;
        }
    } catch (const std::exception& e) {
        std::cerr << "write_silo_stl: " << e.what() << "\n";
        return 1;
    }

    // The layout the analytic walls of a run are built from (build_silo_model).
    const granary::silo::SiloLayout layout = granary::silo::SiloLayout::from(g);
    const double r_bin = layout.bin_radius_m, r_out = layout.outlet_radius_m, z_out = layout.outlet_z_m;
    const granary::dem::SiloMesh mesh =
        granary::dem::make_silo_mesh(r_bin, 0.0, layout.bin_top_z_m, r_out, z_out, facets);

    // Outlet disc for the mass-flow counter: a fan, 10 % wider than the outlet so a centre
    // crossing the outlet plane always crosses the disc. Normal +z.
    std::vector<Triangle> disc;
    const double r_disc = 1.1 * r_out;
    for (int k = 0; k < facets; ++k) {
        const double a0 = 2.0 * std::numbers::pi * k / facets, a1 = 2.0 * std::numbers::pi * (k + 1) / facets;
        disc.push_back({{Vec3(0, 0, z_out), Vec3(r_disc * std::cos(a0), r_disc * std::sin(a0), z_out),
                         Vec3(r_disc * std::cos(a1), r_disc * std::sin(a1), z_out)}});
    }

    try {
        std::filesystem::create_directories(outdir);
        granary::dem::write_stl_ascii(outdir + "/bin.stl", mesh.bin, "bin");
        granary::dem::write_stl_ascii(outdir + "/hopper.stl", mesh.hopper, "hopper");
        granary::dem::write_stl_ascii(outdir + "/outlet.stl", disc, "outlet");
    } catch (const std::exception& e) {
        std::cerr << "write_silo_stl: " << e.what() << "\n";
        return 1;
    }
    nlohmann::json out = {{"case", name},
                          {"facets_around", facets},
                          {"bin_radius_m", r_bin},
                          {"bin_height_m", g.bin_height_m},
                          {"hopper_angle_deg", g.hopper_angle_deg},
                          {"outlet_radius_m", r_out},
                          {"outlet_z_m", z_out},
                          {"bin_stl", outdir + "/bin.stl"},
                          {"hopper_stl", outdir + "/hopper.stl"},
                          {"outlet_stl", outdir + "/outlet.stl"},
                          {"bin_facets", mesh.bin.size()},
                          {"hopper_facets", mesh.hopper.size()}};
    std::cout << out.dump(2) << "\n";
    return 0;
}
