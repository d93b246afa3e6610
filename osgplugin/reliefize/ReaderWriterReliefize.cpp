// osgdb_reliefize: the pseudo-loader "<scene file>.reliefize". Reads the scene (any format osgDB
// reads) and returns it with one ReliefLOD per object (osgRelief::ReliefLODBuilder), so that stock
// tools do what osgreliefize does:
//
//   osgconv -O "minTriangles=500 depthRes=256" town.glb.reliefize town-relief.osgb
//   osgviewer town.osgb.reliefize
//
// Bakes are cached by content beside the scene (<scene>-relief/) unless cache=DIR says where.
#include "../common/PluginOptions.h"

#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefLODBuilder>

#include <osg/Notify>
#include <osgDB/FileNameUtils>
#include <osgDB/FileUtils>
#include <osgDB/ReadFile>
#include <osgDB/Registry>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>

namespace {

using osgReliefPlugins::option;

bool number(const osgDB::Options* options, const std::string& key, double lo, double hi, double& value, std::string& error)
{
    return osgReliefPlugins::numberOption(options, key, lo, hi, value, error);
}

class ReaderWriterReliefize : public osgDB::ReaderWriter
{
public:
    ReaderWriterReliefize()
    {
        supportsExtension("reliefize", "osgRelief pseudo-loader: <scene>.reliefize reads the scene with one ReliefLOD per object");
        supportsOption("minTriangles=<N>", "objects with fewer triangles stay meshes (default 200)");
        supportsOption("minRadius=<R>", "smaller objects stay meshes (default 0)");
        supportsOption("maxRadius=<R>", "larger subgraphs are searched for objects inside them (default: no limit)");
        supportsOption("name=<regex>", "only objects whose node or transform name matches");
        supportsOption("cache=<dir>", "the bakes, by content (default: <scene>-relief/ beside the scene)");
        supportsOption("jobs=<N>", "bake threads, each with its own headless context (default: cores)");
        supportsOption("threshold=<pixels>", "each ReliefLOD's switch diameter (default 200)");
        supportsOption("layout=<auto|hull|box|cube6|box6>", "bake layout (default auto)");
        supportsOption("depthRes=<N>", "height texels per side (default: sized for the threshold, 512 at 200 px)");
        supportsOption("colorRes=<N>", "colour texels per side (default 256)");
        supportsOption("noMeasure", "no rendered fidelity verdict per object");
    }

    const char* className() const override { return "osgRelief reliefize pseudo-loader"; }

    ReadResult readObject(const std::string& file, const Options* options) const override { return readNode(file, options); }

    ReadResult readNode(const std::string& file, const Options* options) const override
    {
        if (osgDB::getLowerCaseFileExtension(file) != "reliefize") return ReadResult::FILE_NOT_HANDLED;
        warnUnknown(options);
        const std::string sceneName = osgDB::getNameLessExtension(file);
        const std::string scenePath = osgDB::findDataFile(sceneName, options);
        if (scenePath.empty()) return ReadResult(file + ": the scene " + sceneName + " is not found");
        osgRelief::ReliefLODBuilderOptions o;
        std::string error;
        double minTriangles = o.minTriangles, jobs = 0, depth = o.bake.depthResolution, color = o.bake.colorResolution;
        if (!number(options, "minTriangles", 0, 1e9, minTriangles, error) || !number(options, "minRadius", 0, 1e30, o.minRadius, error) ||
            !number(options, "maxRadius", 0, 1e30, o.maxRadius, error) || !number(options, "jobs", 1, 256, jobs, error) ||
            !number(options, "threshold", 0, 1e6, o.threshold, error) || !number(options, "depthRes", 2, 8192, depth, error) ||
            !number(options, "colorRes", 0, 8192, color, error))
            return ReadResult(file + ": " + error);
        const std::string layout = option(options, "layout");
        if (!layout.empty() && (!osgRelief::parseBakeLayout(layout, o.bake.layout) || o.bake.layout == osgRelief::BakeLayout::Frustum))
            return ReadResult(file + ": option layout=" + layout + " is not one of auto, hull, faces, box, cube6, box6");
        o.minTriangles = unsigned(minTriangles);
        o.jobs = int(jobs);
        o.bake.depthResolution = int(depth);
        o.bake.colorResolution = int(color);
        o.bake.measure = option(options, "noMeasure").empty();
        o.namePattern = option(options, "name");
        const std::string cache = option(options, "cache");
        o.cacheDir = cache.empty() ? osgDB::getNameLessExtension(scenePath) + "-relief" : cache;
        o.progress = [file](int done, int total, int cached) {
            OSG_NOTICE << "osgdb_reliefize: " << file << ": object " << done << " of " << total << " (" << cached << " from the cache)" << std::endl;
        };
        // The scene itself, read with the caller's options less ours (its reader has its own).
        osg::ref_ptr<osg::Node> scene = osgDB::readRefNodeFile(scenePath, options);
        if (!scene) return ReadResult(file + ": cannot read the scene " + scenePath);
        osgRelief::ReliefLODBuilderReport report;
        osg::ref_ptr<osg::Node> out = osgRelief::ReliefLODBuilder(o).build(scene.get(), report, error);
        if (!out) return ReadResult(file + ": " + error);
        OSG_NOTICE << "osgdb_reliefize: " << file << ":\n" << report.text() << "cache: " << o.cacheDir << std::endl;
        return out;
    }

private:
    // One warning per option string for what neither this loader nor a scene reader is likely to
    // mean (a misspelt "mintriangles=" would otherwise be ignored).
    void warnUnknown(const Options* options) const
    {
        if (!options || options->getOptionString().empty()) return;
        static std::mutex mutex;
        static std::set<std::string> warned;
        std::lock_guard<std::mutex> lock(mutex);
        if (!warned.insert(options->getOptionString()).second) return;
        for (const auto& u : osgReliefPlugins::unknownOptions(options, supportedOptions()))
            OSG_NOTICE << "osgdb_reliefize: option '" << u.first << "' is not one of osgdb_reliefize's" << u.second
                       << " (osgconv --formats lists them); it is passed on to the scene's reader" << std::endl;
    }
};

}

REGISTER_OSGPLUGIN(reliefize, ReaderWriterReliefize)
