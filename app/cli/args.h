// Command-line parsing for relume-cli: positionals and --options, checked against the options a
// command knows (an unknown option is a usage error).
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

namespace relume::cli {

struct UsageError {
    std::string message;
};

class Args {
public:
    // flags: options without a value; valued: options that take one (may repeat).
    Args(const std::vector<std::string>& argv, const std::set<std::string>& flags,
         const std::set<std::string>& valued);
    bool ok() const { return error_.empty(); }
    const std::string& error() const { return error_; }

    const std::vector<std::string>& positional() const { return positional_; }
    bool has(const std::string& opt) const { return values_.count(opt) > 0; }
    std::string get(const std::string& opt, const std::string& fallback = {}) const;
    std::vector<std::string> all(const std::string& opt) const;
    // Numbers: false (and error set) when present but not a number in [lo, hi].
    bool getInt(const std::string& opt, int& out, int lo, int hi);
    bool getDouble(const std::string& opt, double& out, double lo, double hi);

private:
    std::vector<std::string> positional_;
    std::multimap<std::string, std::string> values_;
    std::string error_;
};

} // namespace relume::cli
