// Command-line parsing for relume-cli, on CLI11: positionals and --options, checked against the
// options a command knows. The rules every command shares:
//  - an unknown option is a usage error that names it;
//  - a valued option takes one value (`--k 5` or `--k=5`); given twice it is a usage error,
//    unless the command lets it repeat (relight's --light);
//  - a flag is on when given (`--json`), and takes an explicit boolean too: `--json=0`,
//    `--json=false`, `--json=off` and `--json=no` mean off, `=1/true/on/yes` on; anything else is
//    a usage error. A flag given twice takes the last.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

namespace relume::cli {

class Args {
public:
    // flags: options without a value; valued: options that take one; repeatable: the valued
    // options that may be given more than once (read with all()).
    Args(const std::vector<std::string>& argv, const std::set<std::string>& flags,
         const std::set<std::string>& valued, const std::set<std::string>& repeatable = {});
    bool ok() const { return error_.empty(); }
    const std::string& error() const { return error_; }

    const std::vector<std::string>& positional() const { return positional_; }
    // A valued option: given. A flag: given and on.
    bool has(const std::string& opt) const;
    std::string get(const std::string& opt, const std::string& fallback = {}) const;
    std::vector<std::string> all(const std::string& opt) const;
    // Numbers: false (and error set) when present but not a number in [lo, hi].
    bool getInt(const std::string& opt, int& out, int lo, int hi);
    bool getDouble(const std::string& opt, double& out, double lo, double hi);
    // An integer from a fixed set, or a word that stands for one (--block 8|16|32|auto).
    bool getIntChoice(const std::string& opt, int& out, const std::vector<int>& choices,
                      const std::string& word, int wordValue);

private:
    std::vector<std::string> positional_;
    std::map<std::string, std::vector<std::string>> values_;
    std::map<std::string, bool> flags_;
    std::string error_;
};

} // namespace relume::cli
