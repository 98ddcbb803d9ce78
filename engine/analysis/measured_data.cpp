#include "analysis/measured_data.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>

#include "analysis/data_error.hpp"

namespace granary::analysis {

namespace {

constexpr std::array<Quantity, 4> kQuantities = {Quantity::DischargedMass, Quantity::FinesRatio,
                                                 Quantity::FlowRate, Quantity::Porosity};
constexpr std::array<std::string_view, 6> kColumns = {"mixture", "dr", "fines_fraction", "quantity", "x", "y"};
constexpr std::string_view kErrorColumn = "y_err";
constexpr double kMaxMassRatio = 1.0001;   // M/M0 may overshoot 1 by weighing round-off

// One data row, from either format. `location` + a column name is the field to blame.
struct Row {
    std::string location;
    std::string mixture;
    double dr = 0.0, fines_fraction = 0.0;
    Quantity quantity = Quantity::FinesRatio;
    double x = 0.0, y = 0.0;
    std::optional<double> y_err;
    std::string field(std::string_view column) const { return location + std::string(column); }
};

Quantity parse_quantity(std::string_view name, const std::string& field) {
    for (Quantity q : kQuantities)
        if (quantity_name(q) == name) return q;
    throw DataError(field, "unknown quantity '" + std::string(name) +
                               "'; expected discharged_mass, fines_ratio, flow_rate or porosity");
}

bool is_curve(Quantity q) { return q == Quantity::DischargedMass || q == Quantity::FinesRatio; }

void require_non_negative(double value, const std::string& field, const char* what) {
    if (value < 0.0) throw DataError(field, what);
}

// Checks that need only the row itself.
void check_values(const Row& row) {
    if (row.mixture.empty()) throw DataError(row.field("mixture"), "must not be empty");
    if (!(row.dr > 1.0)) throw DataError(row.field("dr"), "diameter ratio must be > 1");
    if (row.fines_fraction < 0.0 || row.fines_fraction > 1.0)
        throw DataError(row.field("fines_fraction"), "must be in [0, 1]");
    if (row.y_err) require_non_negative(*row.y_err, row.field(kErrorColumn), "must not be negative");
    switch (row.quantity) {
        case Quantity::DischargedMass:
            require_non_negative(row.x, row.field("x"), "time since opening must not be negative");
            require_non_negative(row.y, row.field("y"), "mass must not be negative");
            break;
        case Quantity::FinesRatio:
            if (row.x < 0.0 || row.x > kMaxMassRatio) throw DataError(row.field("x"), "M/M0 must be in [0, 1.0001]");
            require_non_negative(row.y, row.field("y"), "fines ratio must not be negative");
            break;
        case Quantity::FlowRate:
            require_non_negative(row.y, row.field("y"), "flow rate must not be negative");
            break;
        case Quantity::Porosity:
            if (row.y < 0.0 || row.y >= 1.0) throw DataError(row.field("y"), "porosity must be in [0, 1)");
            break;
    }
}

MeasuredCase& case_for(MeasuredDataset& dataset, const Row& row) {
    auto it = std::find_if(dataset.cases.begin(), dataset.cases.end(),
                           [&](const MeasuredCase& c) { return c.mixture == row.mixture; });
    if (it == dataset.cases.end()) {
        dataset.cases.push_back({row.mixture, row.dr, row.fines_fraction, {}});
        return dataset.cases.back();
    }
    if (it->dr != row.dr) throw DataError(row.field("dr"), "differs from earlier rows of mixture " + row.mixture);
    if (it->fines_fraction != row.fines_fraction)
        throw DataError(row.field("fines_fraction"), "differs from earlier rows of mixture " + row.mixture);
    return *it;
}

// Checks that need the rows before it (consistency within a mixture and a series).
void append(MeasuredDataset& dataset, const Row& row) {
    MeasuredCase& c = case_for(dataset, row);
    MeasuredSeries& s = c.series[row.quantity];
    const std::string series_name = row.mixture + "/" + std::string(quantity_name(row.quantity));
    if (!s.x.empty() && is_curve(row.quantity) && !(row.x > s.x.back()))
        throw DataError(row.field("x"), "must be greater than the previous x of series " + series_name);
    if (!s.x.empty() && row.y_err.has_value() != !s.y_err.empty())
        throw DataError(row.field(kErrorColumn), "given on some rows of series " + series_name + " but not all");
    s.x.push_back(row.x);
    s.y.push_back(row.y);
    if (row.y_err) s.y_err.push_back(*row.y_err);
}

MeasuredDataset group_rows(const std::vector<Row>& rows) {
    if (rows.empty()) throw DataError("rows", "no data rows");
    MeasuredDataset dataset;
    for (const Row& row : rows) {
        check_values(row);
        append(dataset, row);
    }
    return dataset;
}

// ---- CSV ----

std::string_view trim(std::string_view s) {
    const auto first = s.find_first_not_of(" \t\r");
    if (first == std::string_view::npos) return {};
    return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

// One CSV record (RFC 4180): cells separated by commas; a cell in double quotes may hold commas,
// line breaks and doubled quotes (""). Unquoted cells are trimmed of spaces and tabs, as are the
// spaces around a quoted one.
struct Record {
    std::size_t line = 0;             // where it starts, from 1
    std::vector<std::string> cells;
    bool blank() const { return cells.size() == 1 && cells[0].empty(); }
};

std::vector<Record> read_records(std::string_view text) {
    std::vector<Record> records;
    std::size_t line = 1, i = 0;
    while (i <= text.size()) {
        Record record;
        record.line = line;
        while (true) {   // one cell per pass
            const std::string location = "line " + std::to_string(line);
            while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
            std::string cell;
            if (i < text.size() && text[i] == '"') {
                const std::size_t opened_on = line;
                for (++i;; ++i) {
                    if (i >= text.size())
                        throw DataError("line " + std::to_string(opened_on), "a quoted cell is never closed");
                    if (text[i] == '"' && i + 1 < text.size() && text[i + 1] == '"') {
                        cell += '"';
                        ++i;
                    } else if (text[i] == '"') {
                        ++i;
                        break;
                    } else {
                        if (text[i] == '\n') ++line;
                        cell += text[i];
                    }
                }
                while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r')) ++i;
                if (i < text.size() && text[i] != ',' && text[i] != '\n')
                    throw DataError("line " + std::to_string(line), "text after the closing quote of a cell");
            } else {
                const std::size_t end = std::min(text.find_first_of(",\n", i), text.size());
                const std::string_view raw = trim(text.substr(i, end - i));
                if (raw.find('"') != std::string_view::npos)
                    throw DataError(location, "a quote inside an unquoted cell (quote the whole cell and double the "
                                              "quote: \"a \"\"b\"\"\")");
                cell = std::string(raw);
                i = end;
            }
            record.cells.push_back(std::move(cell));
            if (i < text.size() && text[i] == ',') {
                ++i;
                continue;
            }
            break;   // end of line or of text
        }
        records.push_back(std::move(record));
        if (i >= text.size()) break;
        ++i;   // the newline
        ++line;
    }
    return records;
}

double parse_number(std::string_view cell, const std::string& field) {
    double value = 0.0;
    const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
    if (cell.empty() || error != std::errc() || end != cell.data() + cell.size())
        throw DataError(field, "not a number: '" + std::string(cell) + "'");
    require_finite(value, field);   // from_chars accepts "nan" and "inf"
    return value;
}

bool has_error_column(const std::vector<std::string>& header, const std::string& field) {
    const bool plain = header.size() == kColumns.size();
    const bool with_error = header.size() == kColumns.size() + 1 && header.back() == kErrorColumn;
    if (!(plain || with_error) || !std::equal(kColumns.begin(), kColumns.end(), header.begin()))
        throw DataError(field, "header must be exactly 'mixture,dr,fines_fraction,quantity,x,y' (optionally ',y_err')");
    return with_error;
}

Row row_from_cells(const std::vector<std::string>& cells, std::size_t line_number, bool with_error) {
    Row row;
    row.location = "line " + std::to_string(line_number) + ", column ";
    row.mixture = std::string(cells[0]);
    row.dr = parse_number(cells[1], row.field("dr"));
    row.fines_fraction = parse_number(cells[2], row.field("fines_fraction"));
    row.quantity = parse_quantity(cells[3], row.field("quantity"));
    row.x = parse_number(cells[4], row.field("x"));
    row.y = parse_number(cells[5], row.field("y"));
    if (with_error && !cells[6].empty()) row.y_err = parse_number(cells[6], row.field(kErrorColumn));
    return row;
}

// ---- JSON ----

double number_at(const nlohmann::json& object, std::string_view key, const Row& row) {
    const nlohmann::json& value = object.at(std::string(key));
    if (!value.is_number()) throw DataError(row.field(key), "must be a number");
    const double number = value.get<double>();
    require_finite(number, row.field(key));
    return number;
}

Row row_from_json(const nlohmann::json& object, std::size_t index) {
    Row row;
    row.location = "/rows/" + std::to_string(index) + "/";
    if (!object.is_object()) throw DataError("/rows/" + std::to_string(index), "must be an object");
    for (const auto& [key, value] : object.items())
        if (key != kErrorColumn && std::find(kColumns.begin(), kColumns.end(), key) == kColumns.end())
            throw DataError(row.field(key), "unknown key");
    for (std::string_view key : kColumns)
        if (!object.contains(std::string(key))) throw DataError(row.field(key), "missing");
    const nlohmann::json& mixture = object.at("mixture");
    const nlohmann::json& quantity = object.at("quantity");
    if (!mixture.is_string()) throw DataError(row.field("mixture"), "must be a string");
    if (!quantity.is_string()) throw DataError(row.field("quantity"), "must be a string");
    row.mixture = mixture.get<std::string>();
    row.quantity = parse_quantity(quantity.get<std::string>(), row.field("quantity"));
    row.dr = number_at(object, "dr", row);
    row.fines_fraction = number_at(object, "fines_fraction", row);
    row.x = number_at(object, "x", row);
    row.y = number_at(object, "y", row);
    if (object.contains(std::string(kErrorColumn))) row.y_err = number_at(object, kErrorColumn, row);
    return row;
}

}  // namespace

std::string_view quantity_name(Quantity quantity) {
    switch (quantity) {
        case Quantity::DischargedMass: return "discharged_mass";
        case Quantity::FinesRatio: return "fines_ratio";
        case Quantity::FlowRate: return "flow_rate";
        case Quantity::Porosity: return "porosity";
    }
    return "unknown";
}

const MeasuredSeries* MeasuredCase::find(Quantity quantity) const {
    const auto it = series.find(quantity);
    return it == series.end() ? nullptr : &it->second;
}

MeasuredDataset parse_measured_csv(std::string_view text) {
    if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);   // UTF-8 byte-order mark (spreadsheet exports)
    std::vector<Row> rows;
    const std::vector<Record> records = read_records(text);
    const bool with_error = has_error_column(records.front().cells, "line 1");
    for (std::size_t r = 1; r < records.size(); ++r) {
        const Record& record = records[r];
        if (record.blank()) continue;
        const std::string location = "line " + std::to_string(record.line);
        const std::size_t expected = kColumns.size() + (with_error ? 1 : 0);
        if (record.cells.size() != expected)
            throw DataError(location, "has " + std::to_string(record.cells.size()) + " columns, expected " +
                                          std::to_string(expected));
        rows.push_back(row_from_cells(record.cells, record.line, with_error));
    }
    return group_rows(rows);
}

MeasuredDataset measured_from_json(const nlohmann::json& document) {
    if (!document.is_object()) throw DataError("/", "must be an object with key 'rows'");
    for (const auto& [key, value] : document.items())
        if (key != "rows") throw DataError("/" + key, "unknown key");
    if (!document.contains("rows") || !document.at("rows").is_array())
        throw DataError("/rows", "must be an array");
    std::vector<Row> rows;
    const nlohmann::json& items = document.at("rows");
    for (std::size_t i = 0; i < items.size(); ++i) rows.push_back(row_from_json(items[i], i));
    return group_rows(rows);
}

MeasuredDataset parse_measured_json(std::string_view text) {
    nlohmann::json document;
    try {
        document = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
        throw DataError("/", std::string("malformed JSON: ") + e.what());
    }
    return measured_from_json(document);
}

nlohmann::json to_json(const MeasuredDataset& dataset) {
    nlohmann::json rows = nlohmann::json::array();
    for (const MeasuredCase& c : dataset.cases)
        for (const auto& [quantity, s] : c.series)
            for (std::size_t i = 0; i < s.x.size(); ++i) {
                nlohmann::json row = {{"mixture", c.mixture},    {"dr", c.dr}, {"fines_fraction", c.fines_fraction},
                                      {"quantity", std::string(quantity_name(quantity))}, {"x", s.x[i]}, {"y", s.y[i]}};
                if (!s.y_err.empty()) row[std::string(kErrorColumn)] = s.y_err[i];
                rows.push_back(std::move(row));
            }
    return {{"rows", std::move(rows)}};
}

const MeasuredCase* match_case(const MeasuredDataset& dataset, double dr, double fines_fraction, double tol) {
    const MeasuredCase* found = nullptr;
    for (const MeasuredCase& c : dataset.cases) {
        if (std::abs(c.dr - dr) > tol || std::abs(c.fines_fraction - fines_fraction) > tol) continue;
        if (found) throw DataError("dataset", "mixtures " + found->mixture + " and " + c.mixture + " both match");
        found = &c;
    }
    return found;
}

}  // namespace granary::analysis
