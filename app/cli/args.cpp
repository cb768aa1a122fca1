#include "args.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace relume::cli {

Args::Args(const std::vector<std::string>& argv, const std::set<std::string>& flags,
           const std::set<std::string>& valued) {
    for (size_t i = 0; i < argv.size(); ++i) {
        const std::string& a = argv[i];
        if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && (std::isdigit(a[1]) || a[1] == '.'))) {
            std::string name = a, val;
            const size_t eq = a.find('=');
            const bool hasEq = eq != std::string::npos;
            if (hasEq) {
                name = a.substr(0, eq);
                val = a.substr(eq + 1);
            }
            if (flags.count(name)) {
                values_.emplace(name, "1");
            } else if (valued.count(name)) {
                if (!hasEq) {
                    if (i + 1 >= argv.size()) {
                        error_ = "option " + name + " needs a value";
                        return;
                    }
                    val = argv[++i];
                }
                values_.emplace(name, val);
            } else {
                error_ = "unknown option " + name;
                return;
            }
        } else {
            positional_.push_back(a);
        }
    }
}

std::string Args::get(const std::string& opt, const std::string& fallback) const {
    auto it = values_.find(opt);
    return it == values_.end() ? fallback : it->second;
}

std::vector<std::string> Args::all(const std::string& opt) const {
    std::vector<std::string> v;
    auto [a, b] = values_.equal_range(opt);
    for (auto it = a; it != b; ++it)
        v.push_back(it->second);
    return v;
}

bool Args::getInt(const std::string& opt, int& out, int lo, int hi) {
    if (!has(opt))
        return true;
    const std::string s = get(opt);
    try {
        size_t used = 0;
        const long v = std::stol(s, &used);
        if (used == s.size() && v >= lo && v <= hi) {
            out = int(v);
            return true;
        }
    } catch (...) {
    }
    error_ = opt + " must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi) +
             " (got '" + s + "')";
    return false;
}

bool Args::getDouble(const std::string& opt, double& out, double lo, double hi) {
    if (!has(opt))
        return true;
    const std::string s = get(opt);
    try {
        size_t used = 0;
        const double v = std::stod(s, &used);
        if (used == s.size() && std::isfinite(v) && v >= lo && v <= hi) {
            out = v;
            return true;
        }
    } catch (...) {
    }
    char buf[96];
    std::snprintf(buf, sizeof buf, " must be a number from %g to %g (got '", lo, hi);
    error_ = opt + buf + s + "')";
    return false;
}

} // namespace relume::cli
