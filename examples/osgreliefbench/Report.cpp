// osgreliefbench --report: the paper's Table 1 and Fig. 12, rendered (doc/design.md, Methods, Measurement).
// Every method's shader against the mesh it stands for, per scene, resolution and angle: frame
// time, coverage mismatch, depth error, colour PSNR, and the miss rate against `analytic`; then
// `robust` over several epsilon values as error against frame time, with a gnuplot plot.
#include "Report.h"

#include "../common/ReportIO.h"

#include "City.h"
#include "ImageError.h"
#include "Objects.h"
#include "ReferenceHeightfields.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>
#include <osgRelief/SafetyRadius>

#include <osg/MatrixTransform>

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>

using namespace osgRelief;
using namespace osgReliefScenes;

namespace {

struct Subject
{
    std::string name;
    osg::ref_ptr<osg::Node> mesh; ///< drawn with the city's mesh program (relief.frag's lighting)
    bool heightfield = false;
};

struct Cell
{
    std::string scene, method;
    int res = 0, angle = 0;
    double epsilon = 0.0, ms = 0.0;
    ImageMetrics m;
};

std::string num(double v, int precision)
{
    std::ostringstream s;
    s << std::fixed << std::setprecision(precision) << v;
    return s.str();
}

osg::ref_ptr<osg::Node> lit(osg::Node* mesh)
{
    osg::ref_ptr<osg::Group> g = new osg::Group;
    g->getOrCreateStateSet()->setAttributeAndModes(meshProgram().get());
    g->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_tint", osg::Vec4(1, 1, 1, 1)));
    g->addChild(mesh);
    return g;
}

// The asset of a subject at a resolution: a heightfield as one box view over the unit cube,
// an object baked (auto layout, colour at twice the height resolution up to 1024).
bool assetOf(const Subject& s, int res, HeadlessContext* ctx, ReliefAsset& asset, std::string& error)
{
    if (s.heightfield)
    {
        asset = ReliefAsset();
        asset.boundsMax = glm::dvec3(1.0);
        asset.methods = {Method::Robust, Method::MaxMip};
        ReliefView v;
        v.worldToNormalized = ReliefProjection::box(glm::dvec3(0.0), glm::dvec3(1.0)).worldToNormalized();
        v.heights = reference(s.name, res);
        v.radius = SafetyRadius::compute(v.heights).data();
        asset.views.push_back(v);
        return true;
    }
    BakeOptions o;
    o.depthResolution = res;
    o.colorResolution = std::min(1024, 2 * res);
    o.methods = {Method::Robust, Method::MaxMip};
    BakeReport report;
    return ReliefBaker(ctx).bake(s.mesh.get(), o, asset, report, error);
}

// The same asset with every view's safety radius recomputed at epsilon.
ReliefAsset withEpsilon(ReliefAsset asset, double epsilon)
{
    SafetyRadiusParams p;
    p.epsilon = epsilon;
    for (ReliefView& v : asset.views)
    {
        v.radius = SafetyRadius::compute(v.heights, p).data();
        v.radiusEpsilon = epsilon;
    }
    return asset;
}

const char* shortRenderer(const std::string& description)
{
    return description.find("llvmpipe") != std::string::npos ? "llvmpipe"
        : description.find("NVIDIA") != std::string::npos    ? "NVIDIA"
                                                             : "GPU";
}

// The headless context, or nullptr having said why.
osg::ref_ptr<HeadlessContext> context()
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    if (!ctx) std::cerr << "osgreliefbench: " << error << "\n";
    return ctx;
}

}

// What --report measures: the scenes, sizes, angles, robust's epsilons, the renderer.
struct ReportPlan
{
    std::vector<std::string> names;
    std::vector<int> resolutions, angles;
    std::vector<double> epsilons;
    int figureRes = 256, frames = 3;
    std::string renderer, shortName;
};
const Method kReportMethods[] = {Method::Binary, Method::Exact, Method::Robust, Method::Analytic, Method::MaxMip};

// What it measured: every method's cell, Fig. 12's cells, the meshes' frame times.
struct ReportResults
{
    std::vector<Cell> cells, figure;
    std::vector<std::pair<std::string, double>> meshMs; // "scene res angle" -> ms
};

ReportPlan planReport(const ReportOptions& opt, const HeadlessContext& ctx)
{
    ReportPlan p;
    p.names =
        opt.quick ? std::vector<std::string>{"terrain", "car"} : std::vector<std::string>{"terrain", "grid", "car", "statue", "building"};
    p.resolutions = !opt.resolutions.empty() ? opt.resolutions
        : opt.quick                          ? std::vector<int>{32, 64}
                                             : std::vector<int>{32, 64, 128, 256, 512, 1024};
    p.angles = opt.quick ? std::vector<int>{45} : std::vector<int>{0, 45, 80};
    p.epsilons = opt.quick ? std::vector<double>{0.0, 0.05} : std::vector<double>{0.0, 0.01, 0.02, 0.05, 0.1, 0.2};
    p.figureRes = opt.quick ? 64 : 256;
    p.frames = opt.quick ? 1 : 3;
    p.renderer = ctx.description();
    p.shortName = shortRenderer(p.renderer);

    return p;
}

// Every scene at every size and angle: the mesh, then each method's imposter against it.
bool measureReport(const ReportOptions& opt, const ReportPlan& p, HeadlessContext* context, std::chrono::steady_clock::time_point start,
                   ReportResults& out)
{
    std::string error;
    const std::vector<std::string>& names = p.names;
    const std::vector<int>& resolutions = p.resolutions;
    const std::vector<int>& angles = p.angles;
    const int figureRes = p.figureRes;
    const std::vector<double>& epsilons = p.epsilons;
    const int frames = p.frames;
    const auto& methods = kReportMethods;
    std::vector<Cell>& cells = out.cells;
    std::vector<Cell>& figure = out.figure;
    std::vector<std::pair<std::string, double>>& meshMs = out.meshMs;
    ErrorCamera cam(context, 800, 600);
    for (const std::string& name : names)
    {
        Subject s;
        s.name = name;
        s.heightfield = name == "terrain" || name == "grid";
        // The heightfields' mesh: the heightfield itself at 1024^2 (256^2 quick), 2 M triangles.
        osg::ref_ptr<osg::Node> raw = s.heightfield ? osg::ref_ptr<osg::Node>(heightfieldMesh(reference(name, opt.quick ? 256 : 1024)))
                                                    : osg::ref_ptr<osg::Node>(object(name));
        s.mesh = raw;
        osg::ref_ptr<osg::Node> mesh = lit(raw.get());
        for (int res : resolutions)
        {
            ReliefAsset asset;
            if (!assetOf(s, res, context, asset, error))
            {
                std::cerr << "osgreliefbench: " << name << " at " << res << ": " << error << "\n";
                return false;
            }
            osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
            if (!imposter->setAsset(asset, error))
            {
                std::cerr << "osgreliefbench: " << name << " at " << res << ": " << error << "\n";
                return false;
            }
            imposter->setExactDepth(true);
            const osg::BoundingSphere bs = raw->getBound();
            const double diagonal = glm::length(asset.boundsMax - asset.boundsMin);
            for (int angle : angles)
            {
                cam.aim(bs, angle);
                const Shot meshShot = cam.shoot(mesh.get());
                const double mMs = cam.time(mesh.get(), frames);
                meshMs.push_back({name + " " + std::to_string(res) + " " + std::to_string(angle), mMs});
                imposter->setMethod(Method::Analytic);
                const Shot analytic = cam.shoot(imposter.get());
                // One cell: time, error against the mesh, misses against analytic.
                auto measure = [&](ReliefImposter* drawn, const std::string& method, double epsilon) {
                    Cell c;
                    c.scene = name;
                    c.method = method;
                    c.res = res;
                    c.angle = angle;
                    c.epsilon = epsilon;
                    const Shot shot = cam.shoot(drawn);
                    c.ms = cam.time(drawn, frames);
                    c.m = cam.compare(meshShot, shot, diagonal);
                    c.m.missRate = cam.compare(analytic, shot, diagonal).missRate;
                    return c;
                };
                for (Method m : methods)
                {
                    imposter->setMethod(m);
                    const Cell c = measure(imposter.get(), methodName(m), 0.0);
                    cells.push_back(c);
                    if (angle == 45 && res == figureRes && m != Method::Robust) figure.push_back(c);
                }
                std::cerr << "report: " << name << " " << res << "^2 at " << angle << " degrees done ("
                          << num(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0) << " s)\n";
                // Fig. 12: robust over epsilon, at 45 degrees and one resolution.
                if (angle != 45 || res != figureRes) continue;
                for (double e : epsilons)
                {
                    osg::ref_ptr<ReliefImposter> robust = new ReliefImposter;
                    if (!robust->setAsset(withEpsilon(asset, e), error))
                    {
                        std::cerr << "osgreliefbench: " << error << "\n";
                        return false;
                    }
                    robust->setExactDepth(true);
                    robust->setMethod(Method::Robust);
                    figure.push_back(measure(robust.get(), "robust", e));
                }
            }
        }
    }
    return true;
}

// The tables, one per angle (each cell "ms / coverage % / depth % / PSNR / miss %") and Fig. 12
// as numbers, into `md` and `csv`; false where a figure is not finite.
void whichMethod(const ReportPlan& p, const ReportResults& res, std::ostringstream& md);

bool reportTables(const ReportOptions& opt, const ReportPlan& p, const ReportResults& res, std::ostringstream& md, std::ostringstream& csv)
{
    const std::vector<std::string>& names = p.names;
    const std::vector<int>& resolutions = p.resolutions;
    const std::vector<int>& angles = p.angles;
    const int figureRes = p.figureRes;
    const int frames = p.frames;
    const std::string& renderer = p.renderer;
    const std::string& shortName = p.shortName;
    const auto& methods = kReportMethods;
    const std::vector<Cell>& cells = res.cells;
    const std::vector<Cell>& figure = res.figure;
    const std::vector<std::pair<std::string, double>>& meshMs = res.meshMs;
    csv << "renderer,scene,res,angle,method,epsilon,ms,mesh_ms,coverage_mismatch,depth_mean,depth_max,psnr_db,miss_rate\n";
    md << "Renderer: " << renderer << ". Machine: " << osgReliefExamples::machineDescription() << ". 800x600, the object's bounding "
       << "sphere seen from 3 radii with a 40-degree field of view (it fills about 550 pixels of the height), polar angle 0 (from "
       << "above), 45 or 80 (grazing), azimuth 35 degrees. Frame time: median wall time of " << frames << " frame(s), 800x600 float "
       << "colour and depth read back; on a CPU rasterizer compare ratios within one run only. Every imposter writes exact depth. "
       << "Meshes and imposters are lit alike (light 0, ambient and diffuse). Heightfield scenes: the mesh is the heightfield at "
       << (opt.quick ? 256 : 1024) << "^2; objects are baked with the auto layout, colour at twice the height resolution (at most "
       << "1024^2). Each method cell: ms / coverage mismatch % / mean depth error (% of the diagonal) / PSNR dB / miss rate against "
       << "analytic %.\n";
    bool finite = true;
    for (int angle : angles)
    {
        md << "\n#### " << angle << " degrees\n\n| renderer | scene | res | mesh ms |";
        for (Method m : methods) md << " " << methodName(m) << " |";
        md << "\n|---|---|---|---|---|---|---|---|---|\n";
        for (const std::string& name : names)
            for (int res : resolutions)
            {
                double mMs = 0;
                for (const auto& p : meshMs)
                    if (p.first == name + " " + std::to_string(res) + " " + std::to_string(angle)) mMs = p.second;
                md << "| " << shortName << " | " << name << " | " << res << " | " << num(mMs, 1) << " |";
                for (const Cell& c : cells)
                    if (c.scene == name && c.res == res && c.angle == angle)
                    {
                        md << " " << num(c.ms, 1) << " / " << num(100 * c.m.coverageMismatch, 2) << " / " << num(100 * c.m.depthMean, 3)
                           << " / " << num(c.m.psnr, 1) << " / " << num(100 * c.m.missRate, 2) << " |";
                        csv << '"' << renderer << "\"," << c.scene << "," << c.res << "," << c.angle << "," << c.method << ",0," << c.ms
                            << "," << mMs << "," << c.m.coverageMismatch << "," << c.m.depthMean << "," << c.m.depthMax << "," << c.m.psnr
                            << "," << c.m.missRate << "\n";
                        finite = finite && std::isfinite(c.ms) && std::isfinite(c.m.coverageMismatch) && std::isfinite(c.m.depthMean) &&
                            !std::isnan(c.m.psnr) && std::isfinite(c.m.missRate);
                    }
                md << "\n";
            }
    }
    // Fig. 12 as numbers.
    md << "\n#### Fig. 12: error against frame time (" << figureRes << "^2, 45 degrees)\n\n| renderer | scene | method | epsilon | ms | "
       << "PSNR dB | miss rate % | coverage mismatch % |\n|---|---|---|---|---|---|---|---|\n";
    for (const Cell& c : figure)
    {
        md << "| " << shortName << " | " << c.scene << " | " << c.method << " | "
           << (c.method == "robust" ? num(c.epsilon, 2) : std::string("-")) << " | " << num(c.ms, 1) << " | " << num(c.m.psnr, 1) << " | "
           << num(100 * c.m.missRate, 2) << " | " << num(100 * c.m.coverageMismatch, 2) << " |\n";
        if (c.method == "robust")
            csv << '"' << renderer << "\"," << c.scene << "," << c.res << "," << c.angle << ",robust," << c.epsilon << "," << c.ms << ",,"
                << c.m.coverageMismatch << "," << c.m.depthMean << "," << c.m.depthMax << "," << c.m.psnr << "," << c.m.missRate << "\n";
        finite = finite && std::isfinite(c.ms) && !std::isnan(c.m.psnr) && std::isfinite(c.m.missRate);
    }
    whichMethod(p, res, md);
    return finite;
}

// The report's advice, from its own cells: per scene (a kind of content), the method with the
// least frame time summed over every size and angle among those that miss at most 0.1% of
// analytic's pixels in every cell (analytic, the exact reference, always qualifies), and the
// fastest one that does not qualify, with its worst miss rate.
void whichMethod(const ReportPlan& p, const ReportResults& res, std::ostringstream& md)
{
    const double allowed = 0.001;
    md << "\n#### Which method\n\nPer scene, summed over its " << p.resolutions.size() * p.angles.size()
       << " sizes and angles: the fastest method that misses at most " << num(100 * allowed, 1)
       << "% of the exact (analytic) imposter's pixels in each of them.\n\n";
    for (const std::string& name : p.names)
    {
        struct Sum
        {
            std::string method;
            double ms = 0.0, worstMiss = 0.0;
            int cells = 0;
        };
        std::vector<Sum> sums;
        for (Method m : kReportMethods)
        {
            Sum s;
            s.method = methodName(m);
            for (const Cell& c : res.cells)
                if (c.scene == name && c.method == s.method)
                {
                    s.ms += c.ms;
                    s.worstMiss = std::max(s.worstMiss, c.m.missRate);
                    ++s.cells;
                }
            if (s.cells > 0) sums.push_back(s);
        }
        const Sum* best = nullptr;
        const Sum* faster = nullptr;
        const Sum* exact = nullptr;
        for (const Sum& s : sums)
        {
            if (s.method == "analytic") exact = &s;
            const bool ok = s.method == "analytic" || s.worstMiss <= allowed;
            if (ok && (!best || s.ms < best->ms)) best = &s;
        }
        if (!best) continue;
        for (const Sum& s : sums)
            if (s.ms < best->ms && (!faster || s.ms < faster->ms)) faster = &s;
        md << "- " << name << ": **" << best->method << "**, " << num(best->ms, 1) << " ms";
        if (exact && best != exact) md << " (" << num(best->ms / std::max(exact->ms, 1e-9), 2) << "x analytic's)";
        if (faster)
            md << "; " << faster->method << " is faster (" << num(faster->ms, 1) << " ms) but misses up to " << num(100 * faster->worstMiss, 2)
               << "% of the pixels";
        md << ".\n";
    }
}

// The plot: one panel per scene, miss rate against frame time; robust's epsilon as a line.
bool reportPlot(const ReportOptions& opt, const ReportPlan& p, const ReportResults& res)
{
    const std::vector<std::string>& names = p.names;
    const int figureRes = p.figureRes;
    const std::string& shortName = p.shortName;
    const std::vector<Cell>& figure = res.figure;
    const std::string data = opt.plot + ".dat", script = opt.plot + ".gp";
    std::ostringstream d, g;
    for (const std::string& name : names)
    {
        for (const Cell& c : figure)
            if (c.scene == name && c.method == "robust") d << c.ms << " " << 100 * c.m.missRate << " " << num(c.epsilon, 2) << "\n";
        d << "\n\n";
        for (const Cell& c : figure)
            if (c.scene == name && c.method != "robust") d << c.ms << " " << 100 * c.m.missRate << " " << c.method << "\n";
        d << "\n\n";
    }
    const int n = int(names.size()), cols = std::min(n, 3), rows = (n + cols - 1) / cols;
    g << "set terminal pngcairo size " << 420 * cols << "," << 340 * rows << " font 'sans,9'\n"
      << "set output '" << opt.plot << ".tmp.png'\n"
      << "set multiplot layout " << rows << "," << cols << " title 'Error against frame time, " << figureRes << "^2 at 45 degrees, "
      << shortName << " (robust: epsilon on the line)'\n"
      << "set xlabel 'frame ms (wall)'\nset ylabel 'pixels analytic hits that the method misses, %'\nset key off\nset grid\n";
    for (int k = 0; k < n; ++k)
        g << "set title '" << names[std::size_t(k)] << "'\nplot '" << data << "' index " << 2 * k
          << " using 1:2 with linespoints pt 7 lc rgb '#c03020', "
          << "'' index " << 2 * k << " using 1:2:3 with labels offset 0,0.8 tc rgb '#c03020', "
          << "'' index " << 2 * k + 1 << " using 1:2 with points pt 5 ps 1.2 lc rgb '#2050a0', "
          << "'' index " << 2 * k + 1 << " using 1:2:3 with labels offset 0,-0.9 tc rgb '#2050a0'\n";
    g << "unset multiplot\n";
    if (!osgReliefExamples::writeAtomically("osgreliefbench", data, d.str()) ||
        !osgReliefExamples::writeAtomically("osgreliefbench", script, g.str()))
        return false;
    const std::string command = "gnuplot '" + script + "'";
    if (std::system(command.c_str()) != 0 || std::rename((opt.plot + ".tmp.png").c_str(), opt.plot.c_str()) != 0)
    {
        std::remove((opt.plot + ".tmp.png").c_str());
        std::cerr << "osgreliefbench: the plot needs gnuplot (Debian package gnuplot-nox); the data and script are in " << data << " and "
                  << script << "\n";
        return false;
    }
    std::cerr << "plot: " << opt.plot << "\n";
    return true;
}

int runReport(const ReportOptions& opt)
{
    osg::ref_ptr<HeadlessContext> ctx = context();
    if (!ctx) return 1;
    const auto start = std::chrono::steady_clock::now();
    const ReportPlan plan = planReport(opt, *ctx);
    ReportResults res;
    if (!measureReport(opt, plan, ctx.get(), start, res)) return 1;
    std::ostringstream md, csv;
    const bool finite = reportTables(opt, plan, res, md, csv);
    md << "\nWhole report: " << num(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0) << " s.\n";
    std::cout << md.str();
    if (!opt.markdown.empty() && !osgReliefExamples::writeAtomically("osgreliefbench", opt.markdown, md.str())) return 1;
    if (!opt.csv.empty() && !osgReliefExamples::writeAtomically("osgreliefbench", opt.csv, csv.str())) return 1;
    if (!opt.plot.empty() && !reportPlot(opt, plan, res)) return 1;
    if (!finite)
    {
        std::cerr << "osgreliefbench: a figure of the report is not finite\n";
        return 1;
    }
    return 0;
}

int runLayouts(const ReportOptions& opt)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = context();
    if (!ctx) return 1;
    const auto start = std::chrono::steady_clock::now();
    const int count = opt.quick ? 3 : 20, size = 320;
    const BakeLayout layouts[] = {BakeLayout::Cube6, BakeLayout::Box6, BakeLayout::Auto};
    const double angles[] = {45.0, 80.0};
    ErrorCamera cam(ctx.get(), size, size);
    std::ostringstream md;
    md << "Renderer: " << ctx->description() << ". Machine: " << osgReliefExamples::machineDescription() << ". The city's "
       << "archetypes (osgreliefcity's seed 1) baked at 128^2 height and 256^2 colour, as the city bakes them. Each imposter "
       << "(maxmip, exact depth) against its mesh, " << size << "x" << size << ", the bounding sphere from 2.5 radii at polar "
       << "angles 45 and 80 degrees (azimuth 35), the mean of the two. Cells: PSNR dB / coverage mismatch % / bake s.\n\n"
       << "| archetype | box (m) | cube6 | box6 | auto | auto keeps |\n|---|---|---|---|---|---|\n";
    struct Sum
    {
        double psnr = 0, coverage = 0, seconds = 0;
    } sums[3];
    int cube6Sharper = 0, box6Sharper = 0, box6Tighter = 0;
    bool finite = true;
    for (int a = 0; a < count; ++a)
    {
        osg::ref_ptr<osg::Geode> raw = buildArchetypeMesh(archetypeParams(a));
        osg::ref_ptr<osg::Node> mesh = lit(raw.get());
        const osg::BoundingBox bb = raw->getBoundingBox();
        md << "| " << a << " | " << num(bb.xMax() - bb.xMin(), 0) << " x " << num(bb.yMax() - bb.yMin(), 0) << " x "
           << num(bb.zMax() - bb.zMin(), 0) << " |";
        std::string kept;
        double psnr[3] = {0, 0, 0}, coverage[3] = {0, 0, 0};
        for (int l = 0; l < 3; ++l)
        {
            std::cerr << "osgreliefbench: archetype " << a + 1 << "/" << count << ", " << bakeLayoutName(layouts[l]) << "\n";
            BakeOptions o;
            o.layout = layouts[l];
            o.depthResolution = 128;
            o.colorResolution = 256;
            ReliefAsset asset;
            BakeReport report;
            const auto bakeStart = std::chrono::steady_clock::now();
            if (!ReliefBaker(ctx.get()).bake(raw.get(), o, asset, report, error))
            {
                std::cerr << "osgreliefbench: archetype " << a << ", " << bakeLayoutName(layouts[l]) << ": " << error << "\n";
                return 1;
            }
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - bakeStart).count();
            osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
            if (!imposter->setAsset(asset, error))
            {
                std::cerr << "osgreliefbench: archetype " << a << ": " << error << "\n";
                return 1;
            }
            imposter->setExactDepth(true);
            const double diagonal = glm::length(asset.boundsMax - asset.boundsMin);
            for (double angle : angles)
            {
                cam.aim(raw->getBound(), angle, 2.5);
                const ImageMetrics m = cam.compare(cam.shoot(mesh.get()), cam.shoot(imposter.get()), diagonal);
                psnr[l] += m.psnr / std::size(angles);
                coverage[l] += m.coverageMismatch / std::size(angles);
            }
            finite = finite && std::isfinite(psnr[l]) && std::isfinite(coverage[l]);
            sums[l].psnr += psnr[l] / count;
            sums[l].coverage += coverage[l] / count;
            sums[l].seconds += seconds;
            md << " " << num(psnr[l], 2) << " / " << num(100 * coverage[l], 2) << " / " << num(seconds, 1) << " |";
            if (layouts[l] == BakeLayout::Auto)
                kept = report.views.size() == 1 ? "box" : std::to_string(report.views.size()) + " cube views";
        }
        cube6Sharper += psnr[0] > psnr[1];
        box6Sharper += psnr[1] > psnr[0];
        box6Tighter += coverage[1] < coverage[0];
        md << " " << kept << " |\n";
    }
    md << "| mean | |";
    for (const Sum& s : sums)
        md << " " << num(s.psnr, 2) << " / " << num(100 * s.coverage, 2) << " / " << num(s.seconds / count, 1) << " |";
    md << " |\n\nPSNR higher with cube6 for " << cube6Sharper << " of " << count << " archetypes, with box6 for " << box6Sharper
       << "; coverage mismatch lower with box6 for " << box6Tighter
       << ". Whole run: " << num(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0) << " s.\n";
    std::cout << md.str() << std::flush;
    if (!opt.markdown.empty() && !osgReliefExamples::writeAtomically("osgreliefbench", opt.markdown, md.str())) return 1;
    if (!finite)
    {
        std::cerr << "osgreliefbench: a figure of the layout comparison is not finite\n";
        return 1;
    }
    return 0;
}
