// The osgRelief plugins' -O options ("minTriangles=500 cache=/x"): one value by key, a number in
// a range with an error naming it, and the options a plugin does not know, with a hint where only
// the letter case differs from a known one.
#pragma once

#include <osgDB/Options>
#include <osgDB/ReaderWriter>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace osgReliefPlugins {

/** The value of `key` ("" when absent, "1" for a bare flag). */
inline std::string option(const osgDB::Options* options, const std::string& key)
{
    if (!options) return std::string();
    std::istringstream in(options->getOptionString());
    for (std::string token; in >> token;)
    {
        const std::size_t eq = token.find('=');
        if (token.substr(0, eq) == key) return eq == std::string::npos ? std::string("1") : token.substr(eq + 1);
    }
    return std::string();
}

/** A finite number in [lo, hi]: true when absent (value untouched) or valid; else `error` names
  * the option and its value. */
inline bool numberOption(const osgDB::Options* options, const std::string& key, double lo, double hi, double& value, std::string& error)
{
    const std::string text = option(options, key);
    if (text.empty()) return true;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (*end || !std::isfinite(v) || v < lo || v > hi)
    {
        std::ostringstream e;
        e << "option " << key << "=" << text << " is not a number";
        if (std::isfinite(lo) || std::isfinite(hi)) e << " in [" << lo << ", " << hi << "]";
        error = e.str();
        return false;
    }
    value = v;
    return true;
}

/** The name of a supportsOption() entry ("depthRes=<N>" -> "depthRes"). */
inline std::string optionName(const std::string& entry) { return entry.substr(0, entry.find('=')); }

/** Each token of the option string whose key is none of `known`, with " (did you mean X?)" where
  * it differs from a known name only in letter case. */
inline std::vector<std::pair<std::string, std::string>> unknownOptions(const osgDB::Options* options,
                                                                       const osgDB::ReaderWriter::FormatDescriptionMap& known)
{
    std::vector<std::pair<std::string, std::string>> out;
    if (!options) return out;
    std::istringstream in(options->getOptionString());
    for (std::string token; in >> token;)
    {
        const std::string key = optionName(token);
        bool found = false;
        std::string hint;
        for (const auto& k : known)
        {
            const std::string name = optionName(k.first);
            found = found || name == key;
            if (name.size() == key.size() &&
                std::equal(name.begin(), name.end(), key.begin(), [](char a, char b) { return std::tolower(a) == std::tolower(b); }))
                hint = " (did you mean " + name + "?)";
        }
        if (!found) out.emplace_back(token, hint);
    }
    return out;
}

}
