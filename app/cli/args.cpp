#include "args.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace relume::cli {

namespace {

// A flag's explicit value (`--json=0`): the booleans CLI11 converts, anything else refused.
std::string checkBoolean(std::string& v) {
    static const char* const known[] = {"1", "0", "true", "false", "on", "off", "yes", "no"};
    std::string lower = v;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    for (const char* k : known)
        if (lower == k)
            return {};
    return "takes no value, or one of 1/0, true/false, on/off, yes/no (got '" + v + "')";
}

} // namespace

Args::Args(const std::vector<std::string>& argv, const std::set<std::string>& flags,
           const std::set<std::string>& valued, const std::set<std::string>& repeatable) {
    CLI::App app;
    app.set_help_flag();    // the commands print their own usage
    app.allow_extras(true); // unknown options come back in remaining(), reported below by name
    app.add_option("positional", positional_);
    // -o and --output are one option (given both, it is given twice).
    const bool output = valued.count("-o") && valued.count("--output");
    for (const std::string& name : valued)
        if (!(output && name == "--output"))
            app.add_option(output && name == "-o" ? "-o,--output" : name, values_[name])
                ->take_all()
                ->allow_extra_args(false);
    for (const std::string& name : flags)
        app.add_flag(name, flags_[name])
            ->check(CLI::Validator(checkBoolean, "BOOLEAN"))
            ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    std::vector<std::string> reversed(argv.rbegin(), argv.rend()); // CLI11 pops from the back
    try {
        app.parse(reversed);
    } catch (const CLI::ArgumentMismatch& e) {
        // "--k: 1 required TEXT missing": the option is the text before the first ':'.
        const std::string what = e.what();
        error_ = "option " + what.substr(0, what.find(':')) + " needs a value";
        return;
    } catch (const CLI::ParseError& e) {
        error_ = e.what();
        return;
    }
    for (const std::string& extra : app.remaining()) {
        if (extra == "--")
            continue;
        error_ = "unknown option " + extra.substr(0, extra.find('='));
        return;
    }
    if (output)
        values_["--output"] = values_["-o"];
    for (const auto& [name, v] : values_) {
        if (output && name == "--output")
            continue; // reported as -o/--output
        if (v.size() > 1 && !repeatable.count(name)) {
            error_ = "option " + (output && name == "-o" ? "-o/--output" : name) +
                     " given more than once ('" + v[0] + "', then '" + v[1] + "'): give it once";
            return;
        }
    }
}

bool Args::has(const std::string& opt) const {
    if (auto f = flags_.find(opt); f != flags_.end())
        return f->second;
    auto it = values_.find(opt);
    return it != values_.end() && !it->second.empty();
}

std::string Args::get(const std::string& opt, const std::string& fallback) const {
    auto it = values_.find(opt);
    return it == values_.end() || it->second.empty() ? fallback : it->second.front();
}

std::vector<std::string> Args::all(const std::string& opt) const {
    auto it = values_.find(opt);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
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

bool Args::getIntChoice(const std::string& opt, int& out, const std::vector<int>& choices,
                        const std::string& word, int wordValue) {
    if (!has(opt))
        return true;
    const std::string s = get(opt);
    if (s == word) {
        out = wordValue;
        return true;
    }
    std::string list;
    for (int c : choices) {
        if (s == std::to_string(c)) {
            out = c;
            return true;
        }
        list += std::to_string(c) + ", ";
    }
    error_ = opt + " must be " + list + "or " + word + " (got '" + s + "')";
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
