#include "relume/bench_table.h"

#include <cmath>
#include <cstdio>

namespace relume {

namespace {

std::string csvCell(const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos)
        return s;
    std::string q = "\"";
    for (char c : s) {
        if (c == '"')
            q += '"';
        q += c;
    }
    q += '"';
    return q;
}

std::string mdCell(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '|')
            o += "\\|";
        else if (c == '\n')
            o += ' ';
        else
            o += c;
    }
    return o;
}

} // namespace

std::string BenchTable::csv() const {
    std::string out;
    auto line = [&](const std::vector<std::string>& cells) {
        for (size_t i = 0; i < cells.size(); ++i) {
            if (i)
                out += ',';
            out += csvCell(cells[i]);
        }
        out += "\n";
    };
    line(columns);
    for (const auto& r : rows)
        line(r);
    return out;
}

std::string BenchTable::markdown() const {
    std::string out = "|";
    for (const auto& c : columns)
        out.append(" ").append(mdCell(c)).append(" |");
    out += "\n|";
    for (size_t i = 0; i < columns.size(); ++i)
        out += "---|";
    out += "\n";
    for (const auto& r : rows) {
        out += "|";
        for (size_t i = 0; i < columns.size(); ++i)
            out.append(" ").append(i < r.size() ? mdCell(r[i]) : std::string()).append(" |");
        out += "\n";
    }
    return out;
}

std::string fixed(double v, int decimals) {
    if (!std::isfinite(v))
        return "";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

std::string secondsText(double s) {
    if (!std::isfinite(s))
        return "";
    char buf[64];
    if (s >= 10)
        std::snprintf(buf, sizeof buf, "%.1f", s);
    else if (s >= 0.1)
        std::snprintf(buf, sizeof buf, "%.3f", s);
    else
        std::snprintf(buf, sizeof buf, "%.3g", s);
    return buf;
}

} // namespace relume
