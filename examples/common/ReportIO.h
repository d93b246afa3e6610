// The example programs' report helpers: the machine a figure was measured on, and text files
// written to a temporary file and renamed, so a failure leaves no partial file.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

namespace osgReliefExamples {

/** CPU model, hardware threads and compiler. */
inline std::string machineDescription()
{
    std::string model = "unknown CPU";
    std::ifstream cpu("/proc/cpuinfo");
    for (std::string line; std::getline(cpu, line);)
        if (line.rfind("model name", 0) == 0)
        {
            model = line.substr(line.find(':') + 2);
            break;
        }
    std::ostringstream s;
    s << model << ", " << std::thread::hardware_concurrency() << " hardware threads";
#if defined(__VERSION__)
    s << ", compiler " << __VERSION__;
#endif
    return s.str();
}

inline bool writeAtomically(const std::string& program, const std::string& path, const std::string& text)
{
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) { std::cerr << program << ": cannot write " << tmp << ": " << std::strerror(errno) << "\n"; return false; }
        out << text;
        out.flush();
        if (!out) { std::cerr << program << ": write to " << tmp << " failed: " << std::strerror(errno) << "\n"; std::remove(tmp.c_str()); return false; }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
    {
        std::cerr << program << ": cannot rename " << tmp << " to " << path << ": " << std::strerror(errno) << "\n";
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

}
