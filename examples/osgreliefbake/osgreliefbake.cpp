// osgreliefbake: any file osgDB reads (glTF through osgdb_gltf) into a .relief asset.
//
//   osgreliefbake INPUT OUTPUT.relief [--layout auto|hull|faces|box|frustum|cube6|box6] [--depth-res N] [--switch-size PX]
//                 [--color-res N] [--methods binary,exact,robust,analytic,maxmip] [--epsilon E]
//                 [--frustum cx,cy,cz,ux,uy,uz,vx,vy,vz,nx,ny,nz,apex,height] [--hull-views 6|10|18]
//                 [--no-normals] [--quantize8] [--float32] [--no-measure] [--strict] [--threads N] [--quiet]
#include "../common/CommandLine.h"
#include "../common/SceneIO.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>
#include <osgRelief/Version>

#include <osgDB/ReadFile>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

using namespace osgRelief;

namespace {

bool parseNumbers(const std::string& s, std::vector<double>& out)
{
    out.clear();
    std::stringstream in(s);
    for (std::string item; std::getline(in, item, ',');)
    {
        char* end = nullptr;
        const double v = std::strtod(item.c_str(), &end);
        if (item.empty() || *end || !std::isfinite(v)) return false;
        out.push_back(v);
    }
    return true;
}

int fail(const std::string& what, int code = 1)
{
    std::cerr << "osgreliefbake: " << what << "\n";
    return code;
}

}

int main(int argc, char** argv)
{
    using osgReliefExamples::CommandLine;
    BakeOptions options;
    ReliefWriteOptions write;
    bool quiet = false, frustumGiven = false;
    CommandLine cl("osgreliefbake", "osgreliefbake INPUT OUTPUT.relief [options]",
                   "Bakes a model osgDB can read into a .relief asset: the relief-texture views its imposter draws.");
    cl.value("--layout", "<L>",
             "auto (default: bakes the hull and the box, renders each against the mesh from 14 directions, keeps the better), hull "
             "(views of the whole object from every side, intersected), box (one view from the top), frustum, cube6 (the paper's six "
             "pyramids), box6",
             [&](const std::string& v) {
                 if (!parseBakeLayout(v, options.layout))
                     throw std::runtime_error("--layout expects auto, hull, faces, box, frustum, cube6 or box6, got '" + v + "'");
             });
    cl.value("--switch-size", "<PX>", "the ReliefLOD threshold it will be shown below (default 200): sizes the default --depth-res",
             [&](const std::string& v) { options.switchDiameter = CommandLine::number("--switch-size", v, 1.0, 100000.0); });
    cl.value("--depth-res", "<N>", "height texels per side, 2..8192 (default: sized for --switch-size, 512 at 200 px)",
             [&](const std::string& v) { options.depthResolution = CommandLine::integer("--depth-res", v, 2, 8192); });
    cl.value("--color-res", "<N>", "colour (and normal) texels per side, 0..8192; 0 bakes no colour (default 256)",
             [&](const std::string& v) { options.colorResolution = CommandLine::integer("--color-res", v, 0, 8192); });
    cl.value("--methods", "<LIST>", "methods to carry data for (default maxmip; robust adds the safety radius)", [&](const std::string& v) {
        options.methods.clear();
        std::stringstream in(v);
        for (std::string m; std::getline(in, m, ',');)
        {
            Method method;
            if (!parseMethod(m, method))
                throw std::runtime_error("--methods: unknown method '" + m + "' (expected binary, exact, robust, analytic, maxmip)");
            options.methods.push_back(method);
        }
    });
    cl.value("--epsilon", "<E>", "safety-radius error allowance in [0, 1] (default 0)",
             [&](const std::string& v) { options.epsilon = CommandLine::number("--epsilon", v, 0.0, 1.0); });
    cl.value("--frustum", "<F>",
             "for --layout frustum: base centre, u edge, v edge, normal, apex distance, height: 14 comma-separated numbers",
             [&](const std::string& v) {
                 std::vector<double> n;
                 if (!parseNumbers(v, n) || n.size() != 14)
                     throw std::runtime_error("--frustum expects 14 comma-separated finite numbers, got '" + v + "'");
                 FrustumSpec& f = options.frustum;
                 f.baseCentre = {n[0], n[1], n[2]};
                 f.uEdge = {n[3], n[4], n[5]};
                 f.vEdge = {n[6], n[7], n[8]};
                 f.normal = {n[9], n[10], n[11]};
                 f.apexDistance = n[12];
                 f.height = n[13];
                 frustumGiven = true;
             });
    cl.value("--hull-views", "<N>", "6 (the box's faces), 10 (and the best four diagonals; default) or 18", [&](const std::string& v) { options.hullViews = CommandLine::hullViews("--hull-views", v); });
    cl.flag("--no-carve", "hull: no carve and no cover (thin parts then widen by their bilinear support; 7.8 MB less GPU texture at 512^2)",
            [&] { options.carveResolution = 0; });
    cl.flag("--no-normals", "bake no normals (lighting off)", [&] { options.normals = false; });
    cl.flag("--quantize8", "store heights and normals in 8 bits (default: heights 16, normals 8)", [&] { write.quantize8 = true; });
    cl.flag("--float32", "store heights and normals as 32-bit floats", [&] { write.float32 = true; });
    cl.flag("--no-measure", "do not render the bake against the mesh for a verdict (auto always does)", [&] { options.measure = false; });
    cl.value("--measure-size", "<PX>", "pixels across the bounding sphere in the renders that measure the bake against the mesh (default: the --switch-size, within 32..400)",
             [&](const std::string& v) { options.measureDiameter = CommandLine::integer("--measure-size", v, 8, 4096); });
    cl.value("--measure-samples", "<S>", "S x S samples per pixel in those renders (default 2)",
             [&](const std::string& v) { options.measureSupersample = CommandLine::integer("--measure-samples", v, 1, 8); });
    cl.flag("--strict", "fail (exit 3, nothing written) when the verdict is poor: worst direction over 2% coverage mismatch or under 25 dB",
            [&] { options.strict = true; });
    cl.value("--threads", "<N>", "threads for the CPU precompute (default: all)",
             [&](const std::string& v) { options.threads = CommandLine::integer("--threads", v, 1, 1024); });
    cl.flag("--quiet", "no progress output", [&] { quiet = true; });
    std::vector<std::string> positional;
    {
        std::string error;
        if (!cl.parse(argc, argv, positional, error))
        {
            if (error.rfind("unknown option", 0) == 0) cl.writeHelp(std::cerr);
            return fail(error, 2);
        }
    }
    if (cl.helpAsked())
    {
        cl.writeHelp(std::cout);
        return 0;
    }
    if (positional.size() != 2)
    {
        cl.writeHelp(std::cerr);
        return fail("expected INPUT and OUTPUT.relief", 2);
    }
    const std::string input = positional[0], output = positional[1];
    if (options.layout == BakeLayout::Frustum && !frustumGiven)
        return fail("--layout frustum needs --frustum F: the reverse-perspective view's base centre, u and v edges, "
                    "normal, apex distance and height (14 numbers); there is no default frustum that fits a model",
                    2);
    // Before any work: an output that cannot be written is found now, not after the bake.
    {
        std::string error;
        if (!checkReliefAssetTarget(output, error)) return fail(error, 2);
    }

    if (!quiet) std::cerr << "osgreliefbake " << osgReliefGetVersion() << ": reading " << input << "\n";
    osg::ref_ptr<osg::Node> node = osgDB::readRefNodeFile(input);
    if (!node) return fail(input + ": cannot read it (" + osgReliefExamples::unreadableWhy(input) + ")");

    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    if (!ctx) return fail(error);
    if (!quiet) std::cerr << "GL: " << ctx->description() << "\n";

    if (!quiet)
        options.progress = [](const std::string& stage, double f) {
            const int width = 30, filled = int(std::lround(f * width));
            std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << std::lround(100 * f) << "% "
                      << stage << "            " << std::flush;
            if (f >= 1.0) std::cerr << "\n";
        };
    ReliefBaker baker(ctx.get());
    ReliefAsset asset;
    BakeReport report;
    if (!baker.bake(node.get(), options, asset, report, error))
    {
        // A poor bake under --strict: the report says why, and nothing is written.
        if (options.strict && report.poor)
        {
            std::cout << report.text();
            return fail(input + ": " + error + "; nothing written", 3);
        }
        return fail(input + ": " + error);
    }

    // The mesh's path relative to the asset, so a loader can find it from the asset alone.
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path outDir = fs::absolute(fs::path(output)).parent_path();
    const fs::path rel = fs::relative(fs::absolute(fs::path(input)), outDir, ec);
    asset.source = ec ? fs::absolute(fs::path(input)).string() : rel.generic_string();

    if (!writeReliefAsset(asset, output, write, error)) return fail(error);
    // What drawing it costs: the imposter's textures as it uploads them.
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    const std::size_t gpu = imposter->setAsset(asset, error) ? imposter->getTextureBytes() : 0;
    std::cout << report.text() << "wrote " << output << " (" << fs::file_size(output) << " bytes, " << std::fixed << std::setprecision(1)
              << gpu / 1e6 << " MB of GPU textures, layout " << report.layout << ", source " << asset.source << ")\n";
    // (A poor verdict was said once already: the baker warns through OSG's notify stream, and
    // the report above repeats it with the figures.)
    return 0;
}
