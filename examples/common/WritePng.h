// The example programs' PNG writer: 8 bits per channel through OpenImageIO, written to a
// temporary file beside the target and then renamed, so a failure leaves no partial file.
#pragma once

#include <osgRelief/Version>

#include <OpenImageIO/imageio.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

namespace osgReliefExamples {

/** Rows from the top. `program` names the writer in the file and in error messages. */
inline bool writePng(const std::string& program, const std::string& path, int width, int height, int channels,
                     const std::vector<unsigned char>& pixels)
{
    const std::string tmp = path + ".tmp.png";
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    spec.attribute("Software", program + " " + osgReliefGetVersion());
    if (!out || !out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) || !out->close())
    {
        std::cerr << program << ": writing " << tmp << " failed: " << (out ? out->geterror() : OIIO::geterror()) << "\n";
        std::remove(tmp.c_str());
        return false;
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
