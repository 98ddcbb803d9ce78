#pragma once
// Measured lab data (the lab rig of thesis §3.2) as uploaded: CSV or the equivalent JSON,
// validated fully and grouped per mixture.
//
// CSV: header exactly  mixture,dr,fines_fraction,quantity,x,y  with an optional ,y_err column
// (an empty y_err cell means no error bar). RFC 4180: a cell in double quotes may hold commas,
// line breaks and doubled quotes ("A" is the mixture A); blank lines are ignored.
// JSON: {"rows": [{"mixture": "A", "dr": 2.16, "fines_fraction": 0.1, "quantity": "fines_ratio",
//                  "x": 0.05, "y": 1.3, "y_err": 0.1}, ...]}   (y_err optional, no other keys).
//
// quantity         x                                  y
// discharged_mass  time since the outlet opened [s]   cumulative discharged mass [kg]
// fines_ratio      cumulative M/M0, in [0, 1.0001]    phi_F / phi_F0
// flow_rate        ignored (give 0)                   mass flow rate [kg/s], one row per repetition
// porosity         ignored (give 0)                   bed porosity, one row per repetition
// x must be strictly increasing within a mixture's discharged_mass and fines_ratio series.
// Errors name the place: "line 7, column y" (CSV) or "/rows/6/y" (JSON pointer).
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace granary::analysis {

enum class Quantity { DischargedMass, FinesRatio, FlowRate, Porosity };
std::string_view quantity_name(Quantity quantity);   // "discharged_mass", "fines_ratio", ...

struct MeasuredSeries {
    std::vector<double> x, y;
    std::vector<double> y_err;   // empty when the series carries no error bars
    bool operator==(const MeasuredSeries&) const = default;
};

struct MeasuredCase {
    std::string mixture;
    double dr = 0.0;                  // diameter ratio coarse / fines
    double fines_fraction = 0.0;      // fill's fines mass fraction phi_F0
    std::map<Quantity, MeasuredSeries> series;
    const MeasuredSeries* find(Quantity quantity) const;   // nullptr when not measured
    bool operator==(const MeasuredCase&) const = default;
};

struct MeasuredDataset {
    std::vector<MeasuredCase> cases;  // in order of first appearance
    bool operator==(const MeasuredDataset&) const = default;
};

// All throw DataError; a dataset without data rows is an error too.
MeasuredDataset parse_measured_csv(std::string_view text);
MeasuredDataset parse_measured_json(std::string_view text);
MeasuredDataset measured_from_json(const nlohmann::json& document);
nlohmann::json to_json(const MeasuredDataset& dataset);   // measured_from_json(to_json(d)) == d

// The case with this dr and fines fraction (each within tol); nullptr when none,
// DataError when several mixtures match.
const MeasuredCase* match_case(const MeasuredDataset& dataset, double dr, double fines_fraction,
                               double tol = 1e-6);

}  // namespace granary::analysis
