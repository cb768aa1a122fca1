// A table of benchmark figures, written as CSV and as a Markdown table from the same cells.
#pragma once

#include "relume/status.h"

#include <string>
#include <vector>

namespace relume {

struct BenchTable {
    std::string name; // file stem: DIR/<name>.csv
    std::vector<std::string> columns;
    std::vector<std::vector<std::string>> rows;

    void add(std::vector<std::string> row) { rows.push_back(std::move(row)); }
    std::string csv() const;      // RFC 4180 quoting where a cell needs it
    std::string markdown() const; // header, separator, rows
};

// "%.*f" of a finite value; "" for NaN or infinity (an empty CSV cell, not "nan").
std::string fixed(double v, int decimals);
// Seconds with enough digits for their size (12.3 s, 0.0421 s, 0.000153 s).
std::string secondsText(double s);

} // namespace relume
