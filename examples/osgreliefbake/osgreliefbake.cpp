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

#include <osg/ApplicationUsage>
#include <osg/ArgumentParser>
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

// The options as osg::ApplicationUsage lists them (-h, --help; osgviewer's format).
osg::ref_ptr<osg::ApplicationUsage> usage()
{
    osg::ref_ptr<osg::ApplicationUsage> u = new osg::ApplicationUsage("osgreliefbake");
    u->setDescription("Bakes a model osgDB can read into a .relief asset (relief-texture imposter views).");
    u->setCommandLineUsage("osgreliefbake INPUT OUTPUT.relief [options]");
    u->addCommandLineOption("--layout <L>",
                            "auto (default: bakes the hull and the box, renders each against the mesh from 14 directions, keeps the "
                            "better), hull (views of the whole object from every side, intersected), box (one view from the top), "
                            "frustum, cube6 (the paper's six pyramids), box6");
    u->addCommandLineOption("--depth-res <N>", "height texels per side, 2..8192 (default 512)");
    u->addCommandLineOption("--color-res <N>", "colour (and normal) texels per side, 0..8192; 0 bakes no colour (default 256)");
    u->addCommandLineOption("--methods <LIST>", "methods to carry data for (default maxmip; robust adds the safety radius)");
    u->addCommandLineOption("--epsilon <E>", "safety-radius error allowance in [0, 1] (default 0)");
    u->addCommandLineOption("--frustum <F>",
                            "for --layout frustum: base centre, u edge, v edge, normal, apex distance, height: 14 comma-separated numbers");
    u->addCommandLineOption("--hull-views <N>", "6 (the box's faces), 10 (and the best four diagonals; default) or 18");
    u->addCommandLineOption("--no-normals", "bake no normals (lighting off)");
    u->addCommandLineOption("--quantize8", "store heights and normals in 8 bits (default: heights 16, normals 8)");
    u->addCommandLineOption("--float32", "store heights and normals as 32-bit floats");
    u->addCommandLineOption("--no-measure", "do not render the bake against the mesh for a verdict (auto always does)");
    u->addCommandLineOption("--strict",
                            "fail (exit 3, nothing written) when the verdict is poor: worst direction over 2% coverage mismatch or under 25 dB");
    u->addCommandLineOption("--threads <N>", "threads for the CPU precompute (default: all)");
    u->addCommandLineOption("--quiet", "no progress output");
    u->addCommandLineOption("-h or --help", "this list");
    return u;
}

// The value after the last `name` on the command line (both removed), as the old parser took
// the last of repeated options; false where the option is not given. An option at the end with
// no value exits 2. (ArgumentParser's own typed read would refuse a value such as "-1" as a
// missing one, and say less than the checks below.)
bool take(osg::ArgumentParser& args, const std::string& name, std::string& value)
{
    bool found = false;
    for (int pos; (pos = args.find(name)) > 0;)
    {
        if (pos + 1 >= args.argc())
        {
            std::cerr << "osgreliefbake: " << name << " needs a value\n";
            std::exit(2);
        }
        value = args[pos + 1];
        args.remove(pos, 2);
        found = true;
    }
    return found;
}

bool flag(osg::ArgumentParser& args, const std::string& name)
{
    bool found = false;
    while (args.read(name)) found = true;
    return found;
}

// An integer option's value in [lo, hi]; exits 2 otherwise.
int integer(const std::string& name, const std::string& v, int lo, int hi)
{
    char* end = nullptr;
    const long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end || x < lo || x > hi)
    {
        std::cerr << "osgreliefbake: " << name << " expects an integer in [" << lo << ", " << hi << "], got '" << v << "'\n";
        std::exit(2);
    }
    return int(x);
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
    osg::ArgumentParser args(&argc, argv);
    osg::ref_ptr<osg::ApplicationUsage> help = usage();
    args.setApplicationUsage(help.get());
    if (flag(args, "-h") || flag(args, "--help"))
    {
        help->write(std::cout, osg::ApplicationUsage::COMMAND_LINE_OPTION);
        return 0;
    }
    BakeOptions options;
    ReliefWriteOptions write;
    std::string v;
    if (take(args, "--layout", v) && !parseBakeLayout(v, options.layout))
        return fail("--layout expects auto, hull, box, frustum, cube6 or box6, got '" + v + "'", 2);
    if (take(args, "--depth-res", v)) options.depthResolution = integer("--depth-res", v, 2, 8192);
    if (take(args, "--color-res", v)) options.colorResolution = integer("--color-res", v, 0, 8192);
    if (take(args, "--threads", v)) options.threads = integer("--threads", v, 1, 1024);
    if (take(args, "--hull-views", v))
    {
        options.hullViews = integer("--hull-views", v, 6, 18);
        if (options.hullViews != 6 && options.hullViews != 10 && options.hullViews != 18)
            return fail("--hull-views expects 6, 10 or 18, got '" + std::to_string(options.hullViews) + "'", 2);
    }
    write.float32 = flag(args, "--float32");
    if (flag(args, "--no-measure")) options.measure = false;
    options.strict = flag(args, "--strict");
    if (take(args, "--methods", v))
    {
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
    if (take(args, "--epsilon", v))
    {
        char* end = nullptr;
        options.epsilon = std::strtod(v.c_str(), &end);
        if (v.empty() || *end || !(options.epsilon >= 0.0 && options.epsilon <= 1.0))
            return fail("--epsilon expects a number in [0, 1], got '" + v + "'", 2);
    }
    const bool frustumGiven = take(args, "--frustum", v);
    if (frustumGiven)
    {
        std::vector<double> n;
        if (!parseNumbers(v, n) || n.size() != 14) return fail("--frustum expects 14 comma-separated finite numbers, got '" + v + "'", 2);
        FrustumSpec& f = options.frustum;
        f.baseCentre = {n[0], n[1], n[2]};
        f.uEdge = {n[3], n[4], n[5]};
        f.vEdge = {n[6], n[7], n[8]};
        f.normal = {n[9], n[10], n[11]};
        f.apexDistance = n[12];
        f.height = n[13];
    }
    if (flag(args, "--no-normals")) options.normals = false;
    write.quantize8 = flag(args, "--quantize8");
    const bool quiet = flag(args, "--quiet");
    std::vector<std::string> positional;
    for (int i = 1; i < args.argc(); ++i)
    {
        if (args.isOption(i))
        {
            help->write(std::cerr, osg::ApplicationUsage::COMMAND_LINE_OPTION);
            return fail(std::string("unknown option '") + args[i] + "'", 2);
        }
        positional.push_back(args[i]);
    }
    if (positional.size() != 2)
    {
        help->write(std::cerr, osg::ApplicationUsage::COMMAND_LINE_OPTION);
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
