// The example programs' scene helpers: an output checked before any work, a scene written to a
// temporary file and renamed (nothing half-written), and a progress bar for bakes.
#pragma once

#include <osg/Node>
#include <osgDB/FileNameUtils>
#include <osgDB/Registry>
#include <osgDB/WriteFile>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>
#include <unistd.h>

namespace osgReliefExamples {

/** Why a model may not have been read, for the error: no osgDB plugin for its extension (glTF's
  * is this project's osgdb_gltf / osgdb_glb, found through OSG_LIBRARY_PATH=<build>/lib or once
  * installed), else that the file is missing or malformed. */
inline std::string unreadableWhy(const std::string& path)
{
    const std::string ext = osgDB::getLowerCaseFileExtension(path);
    if (!std::filesystem::exists(path)) return "no such file";
    if (!ext.empty() && !osgDB::Registry::instance()->getReaderWriterForExtension(ext))
    {
        std::string why = "no osgDB plugin reads ." + ext + " files here";
        if (ext == "gltf" || ext == "glb")
            why += " (this project's osgdb_" + ext + ": set OSG_LIBRARY_PATH to the build's lib folder, or install it)";
        return why;
    }
    return "its plugin refused it, or it is malformed; see the messages above";
}

/** An output osgDB can write, in a folder that exists and can be written. */
inline bool checkSceneOutput(const std::string& out, std::string& error)
{
    namespace fs = std::filesystem;
    const std::string ext = osgDB::getLowerCaseFileExtension(out);
    if (ext.empty() || ext == "relief")
    {
        error = out + ": name the scene file to write with an extension osgDB writes (.osgb, .osgt, .ive)";
        return false;
    }
    if (!osgDB::Registry::instance()->getReaderWriterForExtension(ext))
    {
        error = out + ": no osgDB plugin writes ." + ext + " files";
        return false;
    }
    const fs::path dir = fs::absolute(fs::path(out)).parent_path();
    if (!fs::is_directory(dir))
    {
        error = out + ": the folder " + dir.string() + " does not exist";
        return false;
    }
    if (::access(dir.c_str(), W_OK) != 0)
    {
        error = out + ": the folder " + dir.string() + " cannot be written";
        return false;
    }
    return true;
}

/** Writes `node` beside `out` under a temporary name with the same extension, then renames it.
  * Its size in bytes, or 0 with `error`. */
inline std::uintmax_t writeSceneAtomically(const osg::Node& node, const std::string& out, std::string& error)
{
    namespace fs = std::filesystem;
    const fs::path target = fs::absolute(fs::path(out));
    const fs::path temp = target.parent_path() / ("." + target.stem().string() + ".tmp" + std::to_string(::getpid()) + target.extension().string());
    std::error_code ec;
    if (!osgDB::writeNodeFile(node, temp.string()))
    {
        fs::remove(temp, ec);
        error = out + ": osgDB could not write the scene (see the messages above)";
        return 0;
    }
    fs::rename(temp, target, ec);
    if (ec)
    {
        error = out + ": " + ec.message();
        fs::remove(temp, ec);
        return 0;
    }
    return fs::file_size(target, ec);
}

/** Progress of a bake (done, total, from the cache so far): a bar on a terminal, a line per
  * step otherwise, on stderr. */
inline std::function<void(int, int, int)> progressBar(const std::string& what)
{
    const bool tty = isatty(2);
    return [tty, what](int done, int total, int cached) {
        const int width = 30, filled = total > 0 ? done * width / total : width;
        if (tty)
            std::cerr << "\r  " << what << " [" << std::string(std::size_t(filled), '#') << std::string(std::size_t(width - filled), '.')
                      << "] " << done << "/" << total << " (" << cached << " from the cache)" << (done == total ? "\n" : "") << std::flush;
        else
            std::cerr << "  " << what << ": " << done << "/" << total << " (" << cached << " from the cache)\n";
    };
}

}
