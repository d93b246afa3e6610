// The example programs' PNG writer: 8 bits per channel through osgDB's png plugin (OSG's own,
// installed with it), written to a temporary file beside the target and then renamed, so a
// failure leaves no partial file. No OpenImageIO: the programs stay small enough to carry.
#pragma once

#include <osg/Image>
#include <osgDB/Registry>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

namespace osgReliefExamples {

/** Rows from the top. `program` names the writer in error messages. */
inline bool writePng(const std::string& program, const std::string& path, int width, int height, int channels,
                     const std::vector<unsigned char>& pixels)
{
    const GLenum formats[5] = {0, GL_LUMINANCE, GL_LUMINANCE_ALPHA, GL_RGB, GL_RGBA};
    if (channels < 1 || channels > 4 || width <= 0 || height <= 0 ||
        pixels.size() < std::size_t(width) * std::size_t(height) * std::size_t(channels))
    {
        std::cerr << program << ": " << path << ": no picture to write (" << width << "x" << height << "x" << channels << ")\n";
        return false;
    }
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(width, height, 1, formats[channels], GL_UNSIGNED_BYTE);
    const std::size_t row = std::size_t(width) * channels;
    for (int y = 0; y < height; ++y) // osg::Image rows go up
        std::memcpy(image->data(0, height - 1 - y), pixels.data() + std::size_t(y) * row, row);
    const std::string tmp = path + ".tmp.png";
    const osgDB::ReaderWriter::WriteResult r = osgDB::Registry::instance()->writeImage(*image, tmp, nullptr);
    if (!r.success())
    {
        std::cerr << program << ": writing " << tmp
                  << " failed: " << (r.message().empty() ? std::string("no PNG writer (OSG's osgdb_png plugin) was found") : r.message())
                  << "\n";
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
