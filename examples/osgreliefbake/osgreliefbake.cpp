// osgreliefbake: any file osgDB reads (glTF through osgdb_gltf) into a .relief asset.
//
//   osgreliefbake INPUT OUTPUT.relief [--layout auto|hull|box|frustum|cube6|box6] [--depth-res N]
//                 [--color-res N] [--methods binary,exact,robust,analytic,maxmip] [--epsilon E]
//                 [--frustum cx,cy,cz,ux,uy,uz,vx,vy,vz,nx,ny,nz,apex,height] [--hull-views 6|10|18]
//                 [--no-normals] [--quantize8] [--float32] [--no-measure] [--strict] [--threads N] [--quiet]
#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefBaker>
#include <osgRelief/Version>

#include <osgDB/ReadFile>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

using namespace osgRelief;

namespace {

void usage(std::ostream& out)
{
    out << "usage: osgreliefbake INPUT OUTPUT.relief [options]\n"
           "  --layout L        auto (default: bakes the hull and the box, renders each against the mesh\n"
           "                    from 14 directions, keeps the better), hull (views of the whole object\n"
           "                    from every side, intersected), box (one view from the top), frustum,\n"
           "                    cube6 (the paper's six pyramids), box6\n"
           "  --depth-res N     height texels per side, 2..8192 (default 512)\n"
           "  --color-res N     colour (and normal) texels per side, 0..8192; 0 bakes no colour (default 256)\n"
           "  --methods LIST    methods to carry data for (default maxmip; robust adds the safety radius)\n"
           "  --epsilon E       safety-radius error allowance in [0, 1] (default 0)\n"
           "  --frustum F       for --layout frustum: base centre, u edge, v edge, normal,\n"
           "                    apex distance, height: 14 comma-separated numbers\n"
           "  --hull-views N    6 (the box's faces), 10 (and the best four diagonals; default) or 18\n"
           "  --no-normals      bake no normals (lighting off)\n"
           "  --quantize8       store heights and normals in 8 bits (default: heights 16, normals 8)\n"
           "  --float32         store heights and normals as 32-bit floats\n"
           "  --no-measure      do not render the bake against the mesh for a verdict (auto always does)\n"
           "  --strict          fail (exit 3, nothing written) when the verdict is poor: worst direction\n"
           "                    over 2% coverage mismatch or under 25 dB\n"
           "  --threads N       threads for the CPU precompute (default: all)\n"
           "  --quiet           no progress output\n";
}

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
    std::vector<std::string> positional;
    BakeOptions options;
    ReliefWriteOptions write;
    bool quiet = false, frustumGiven = false;
    for (int i = 1; i < argc; ++i)
    {
        const std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc)
            {
                std::cerr << "osgreliefbake: " << a << " needs a value\n";
                std::exit(2);
            }
            return argv[++i];
        };
        auto integer = [&](int lo, int hi) {
            const std::string v = value();
            char* end = nullptr;
            const long x = std::strtol(v.c_str(), &end, 10);
            if (v.empty() || *end || x < lo || x > hi)
            {
                std::cerr << "osgreliefbake: " << a << " expects an integer in [" << lo << ", " << hi << "], got '" << v << "'\n";
                std::exit(2);
            }
            return int(x);
        };
        if (a == "--help" || a == "-h")
        {
            usage(std::cout);
            return 0;
        }
        else if (a == "--layout")
        {
            const std::string v = value();
            if (!parseBakeLayout(v, options.layout))
                return fail("--layout expects auto, hull, box, frustum, cube6 or box6, got '" + v + "'", 2);
        }
        else if (a == "--depth-res") options.depthResolution = integer(2, 8192);
        else if (a == "--color-res") options.colorResolution = integer(0, 8192);
        else if (a == "--threads") options.threads = integer(1, 1024);
        else if (a == "--hull-views")
        {
            options.hullViews = integer(6, 18);
            if (options.hullViews != 6 && options.hullViews != 10 && options.hullViews != 18)
                return fail("--hull-views expects 6, 10 or 18, got '" + std::to_string(options.hullViews) + "'", 2);
        }
        else if (a == "--float32") write.float32 = true;
        else if (a == "--no-measure") options.measure = false;
        else if (a == "--strict") options.strict = true;
        else if (a == "--methods")
        {
            const std::string v = value();
            options.methods.clear();
            std::stringstream in(v);
            for (std::string m; std::getline(in, m, ',');)
            {
                Method method;
                if (!parseMethod(m, method))
                    return fail("--methods: unknown method '" + m + "' (expected binary, exact, robust, analytic, maxmip)", 2);
                options.methods.push_back(method);
            }
        }
        else if (a == "--epsilon")
        {
            const std::string v = value();
            char* end = nullptr;
            options.epsilon = std::strtod(v.c_str(), &end);
            if (v.empty() || *end || !(options.epsilon >= 0.0 && options.epsilon <= 1.0))
                return fail("--epsilon expects a number in [0, 1], got '" + v + "'", 2);
        }
        else if (a == "--frustum")
        {
            frustumGiven = true;
            const std::string v = value();
            std::vector<double> n;
            if (!parseNumbers(v, n) || n.size() != 14)
                return fail("--frustum expects 14 comma-separated finite numbers, got '" + v + "'", 2);
            FrustumSpec& f = options.frustum;
            f.baseCentre = {n[0], n[1], n[2]};
            f.uEdge = {n[3], n[4], n[5]};
            f.vEdge = {n[6], n[7], n[8]};
            f.normal = {n[9], n[10], n[11]};
            f.apexDistance = n[12];
            f.height = n[13];
        }
        else if (a == "--no-normals") options.normals = false;
        else if (a == "--quantize8") write.quantize8 = true;
        else if (a == "--quiet") quiet = true;
        else if (!a.empty() && a[0] == '-')
        {
            usage(std::cerr);
            return fail("unknown option '" + a + "'", 2);
        }
        else positional.push_back(a);
    }
    if (positional.size() != 2)
    {
        usage(std::cerr);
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
    if (!node) return fail(input + ": cannot read it (no osgDB plugin took it, or it is malformed; see the messages above)");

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
    std::cout << report.text() << "wrote " << output << " (" << fs::file_size(output) << " bytes, layout " << report.layout << ", source "
              << asset.source << ")\n";
    // (A poor verdict was said once already: the baker warns through OSG's notify stream, and
    // the report above repeats it with the figures.)
    return 0;
}
