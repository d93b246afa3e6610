// osgreliefize: any scene osgDB reads into the same scene with one ReliefLOD per object
// (osgRelief::ReliefLODBuilder), written where osgDB writes it (.osgb, .osgt, .ive...).
//
//   osgreliefize IN OUT [--min-triangles N] [--name REGEX] [--min-radius R] [--max-radius R]
//                [--max-depth N] [--cache DIR] [--jobs N] [--shard K/N] [--threshold PX]
//                [--layout L] [--depth-res N] [--color-res N] [--no-measure] [--quiet]
#include "../common/CommandLine.h"
#include "../common/SceneIO.h"

#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefLODBuilder>
#include <osgRelief/Version>

#include <osgDB/FileNameUtils>
#include <osgDB/ReadFile>
#include <osgDB/Registry>
#include <osgDB/WriteFile>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <unistd.h>

using namespace osgRelief;
using osgReliefExamples::CommandLine;
namespace fs = std::filesystem;

namespace {

int fail(const std::string& what, int code = 1)
{
    std::cerr << "osgreliefize: " << what << "\n";
    return code;
}

}

int main(int argc, char** argv)
{
    ReliefLODBuilderOptions o;
    o.bake.progress = nullptr;
    bool quiet = false;
    std::string cache, shard;
    CommandLine cl("osgreliefize", "osgreliefize IN OUT [options]",
                   "Wraps each object of a scene in a ReliefLOD over its mesh and its baked imposter (shared objects baked once, "
                   "bakes cached by content), and writes the scene. With --shard K/N it bakes only the K-th of N parts into the cache; "
                   "a last run without --shard assembles.");
    cl.value("--min-triangles", "<N>", "objects with fewer triangles stay meshes (default 200)",
             [&](const std::string& v) { o.minTriangles = unsigned(CommandLine::integer("--min-triangles", v, 0, 1 << 30)); });
    cl.value("--name", "<REGEX>", "only objects whose node (or transform) name matches (ECMAScript, searched)",
             [&](const std::string& v) { o.namePattern = v; });
    cl.value("--min-radius", "<R>", "smaller objects stay meshes (the object's own units; default 0)",
             [&](const std::string& v) { o.minRadius = CommandLine::number("--min-radius", v, 0.0, 1e30); });
    cl.value("--max-radius", "<R>", "larger subgraphs are searched for objects inside them (default: no limit)",
             [&](const std::string& v) { o.maxRadius = CommandLine::number("--max-radius", v, 0.0, 1e30); });
    cl.value("--max-depth", "<N>", "how deep below the root objects are looked for (default 64)",
             [&](const std::string& v) { o.maxDepth = CommandLine::integer("--max-depth", v, 0, 100000); });
    cl.value("--cache", "<DIR>", "the bakes, by content (default: OUT's folder, <OUT name>-relief/)", [&](const std::string& v) { cache = v; });
    cl.value("--jobs", "<N>", "bake threads, each with its own headless GL context (default: cores)",
             [&](const std::string& v) { o.jobs = CommandLine::integer("--jobs", v, 1, 256); });
    cl.value("--shard", "<K/N>", "bake only part K of N (1 <= K <= N) into the cache; write no scene", [&](const std::string& v) { shard = v; });
    cl.value("--threshold", "<PX>", "each ReliefLOD's switch diameter in pixels (default 200)",
             [&](const std::string& v) { o.threshold = CommandLine::number("--threshold", v, 0.0, 1e6); });
    cl.value("--layout", "<L>", "bake layout: auto (default), hull, faces, box, cube6, box6", [&](const std::string& v) {
        if (!parseBakeLayout(v, o.bake.layout) || o.bake.layout == BakeLayout::Frustum)
            throw std::runtime_error("--layout expects auto, hull, box, cube6 or box6, got '" + v + "'");
    });
    cl.value("--depth-res", "<N>", "height texels per side (default: sized for --threshold, 512 at 200 px)",
             [&](const std::string& v) { o.bake.depthResolution = CommandLine::integer("--depth-res", v, 2, 8192); });
    cl.value("--color-res", "<N>", "colour texels per side (default 256)",
             [&](const std::string& v) { o.bake.colorResolution = CommandLine::integer("--color-res", v, 0, 8192); });
    cl.value("--hull-views", "<N>", "hull: 6 (the box's faces), 10 (and the best four diagonals; default) or 18", [&](const std::string& v) { o.bake.hullViews = CommandLine::hullViews("--hull-views", v); });
    cl.flag("--no-carve",
            "hull: no carve and no cover (thin parts then widen by their bilinear support; the imposters draw in about a quarter of "
            "the time on llvmpipe, doc/city.md)",
            [&] { o.bake.carveResolution = 0; });
    cl.flag("--no-measure", "no rendered fidelity verdict per object (auto measures its candidates in any case)", [&] { o.bake.measure = false; });
    cl.flag("--quiet", "no progress output", [&] { quiet = true; });
    std::vector<std::string> positional;
    {
        std::string error;
        if (!cl.parse(argc, argv, positional, error)) return fail(error, 2);
    }
    if (cl.helpAsked())
    {
        cl.writeHelp(std::cout);
        return 0;
    }
    if (positional.size() != 2)
    {
        cl.writeHelp(std::cerr);
        return fail("expected IN and OUT", 2);
    }
    const std::string in = positional[0], out = positional[1];
    if (!shard.empty())
    {
        int k = 0, n = 0;
        char extra = 0;
        if (std::sscanf(shard.c_str(), "%d/%d%c", &k, &n, &extra) != 2 || n < 1 || k < 1 || k > n)
            return fail("--shard expects K/N with 1 <= K <= N, got '" + shard + "'", 2);
        o.shardIndex = k - 1;
        o.shardCount = n;
    }
    o.cacheDir = cache.empty() ? (fs::absolute(fs::path(out)).parent_path() / (fs::path(out).stem().string() + "-relief")).string() : cache;
    // Before any work: the output (unless a shard writes none).
    std::string error;
    if (o.shardCount == 1 && !osgReliefExamples::checkSceneOutput(out, error)) return fail(error, 2);

    if (!quiet) std::cerr << "osgreliefize " << osgReliefGetVersion() << ": reading " << in << "\n";
    osg::ref_ptr<osg::Node> scene = osgDB::readRefNodeFile(in);
    if (!scene) return fail(in + ": cannot read it (" + osgReliefExamples::unreadableWhy(in) + ")");
    if (!quiet) o.progress = osgReliefExamples::progressBar("objects");
    ReliefLODBuilderReport report;
    osg::ref_ptr<osg::Node> result = ReliefLODBuilder(o).build(scene.get(), report, error);
    if (!result) return fail(error);
    std::cout << report.text() << "cache: " << o.cacheDir << "\n";
    if (o.shardCount > 1)
    {
        std::cout << "shard " << o.shardIndex + 1 << "/" << o.shardCount << ": baked into the cache; run without --shard to assemble\n";
        return report.failed ? 1 : 0;
    }
    const std::uintmax_t bytes = osgReliefExamples::writeSceneAtomically(*result, out, error);
    if (bytes == 0) return fail(error);
    std::cout << "wrote " << out << " (" << bytes << " bytes)\n";
    return report.failed ? 1 : 0;
}
