// osgreliefcity: the procedural city, every building a ReliefLOD, interactive or headless.
//
//   osgreliefcity [--buildings N | --big] [--archetypes N] [--seed S] [--cache DIR | --no-cache]
//                 [--jobs N] [--layout L] [--depth-res N] [--color-res N] [--threshold PX] [--cross-fade B]
//                 [--method M] [--paged [--tile-blocks N] [--page-range M] [--max-tiles N]]
//   interactive (a display):   osgreliefcity [city options]
//   headless (EGL):            osgreliefcity --headless [--frames N] [--out city.png]
//                                            [--path camera.path] [--width W --height H]
//                                            [--mode auto|mesh|imposter] [--show-choice]
//   benchmark:                 osgreliefcity --bench [--frames N] [--markdown FILE] [--csv FILE]
#include "../common/CommandLine.h"
#include "../common/ReportIO.h"
#include "../common/WritePng.h"

#include "City.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>
#include <osgRelief/Version>

#include <osg/AnimationPath>
#include <osg/Geode>
#include <osg/LightSource>
#include <osg/PagedLOD>
#include <osgDB/DatabasePager>
#include <osgDB/WriteFile>
#include <osgGA/DriveManipulator>
#include <osgGA/FlightManipulator>
#include <osgGA/KeySwitchMatrixManipulator>
#include <osgGA/TerrainManipulator>
#include <osgGA/TrackballManipulator>
#include <osgText/Text>
#include <osgViewer/CompositeViewer>
#include <osgViewer/Viewer>
#include <osgViewer/ViewerEventHandlers>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <numeric>
#include <sstream>
#include <thread>
#include <unistd.h>

using namespace osgReliefScenes;
using osgRelief::ReliefLOD;

namespace {

int fail(const std::string& message, int code = 1)
{
    std::cerr << "osgreliefcity: " << message << "\n";
    return code;
}

struct Settings
{
    CityOptions city;
    bool headless = false, bench = false, showChoice = false, exactDepth = false;
    int frames = 60, width = 1280, height = 720, maxTiles = 0, supersample = 2, memoryCycles = 0, views = 1;
    double maxGrowth = -1.0;
    std::string out = "city.png", pathFile, mode = "auto", markdown, csv;
    osgRelief::Method method = osgRelief::Method::MaxMip;
};

// The options, read by osg::ArgumentParser and listed by osg::ApplicationUsage (CommandLine.h).
// False with `error` for a bad one; exits 0 after printing the list for --help.
bool parse(int& argc, char** argv, Settings& s, std::string& error)
{
    using osgReliefExamples::CommandLine;
    s.city.cacheDir = "osgrelief-city-cache";
    CommandLine cl("osgreliefcity", "osgreliefcity [options]",
                   "A procedural city of ReliefLODs over baked building archetypes: a window, or headless frames and a benchmark. "
                   "Keys (interactive): m method, o mesh/imposter/auto, t tint by choice, +/- threshold, e exact depth, c cross-fade, "
                   "p screenshot, s stats, f full screen, 1-4 manipulators, h help.");
    auto integer = [](const char* name, int lo, int hi, int& out) {
        return [=, &out](const std::string& v) { out = CommandLine::integer(name, v, lo, hi); };
    };
    auto number = [](const char* name, double lo, double hi, double& out) {
        return [=, &out](const std::string& v) { out = CommandLine::number(name, v, lo, hi); };
    };
    auto text = [](std::string& out) { return [&out](const std::string& v) { out = v; }; };
    // City
    cl.flag("--big", "10000 buildings", [&] { s.city.buildings = 10000; });
    cl.value("--buildings", "<N>", "buildings (default 1000)", integer("--buildings", 1, 200000, s.city.buildings));
    cl.value("--archetypes", "<N>", "building archetypes (default 20)", integer("--archetypes", 1, 1000, s.city.archetypes));
    cl.value("--seed", "<S>", "layout and archetype seed (default 1)",
             [&](const std::string& v) { s.city.seed = unsigned(CommandLine::integer("--seed", v, 0, 1 << 30)); });
    cl.value("--cache", "<DIR>", "keep bakes here between runs (default ./osgrelief-city-cache)", text(s.city.cacheDir));
    cl.flag("--no-cache", "bake everything, keep nothing (wins over --cache)", [&] { s.city.cacheDir.clear(); });
    cl.value("--jobs", "<N>", "bake threads, each with its own GL context (default: cores)", integer("--jobs", 1, 256, s.city.jobs));
    cl.value("--layout", "<L>", "how the archetypes are baked: box6 (default), hull, cube6, box", [&](const std::string& v) {
        if (!osgRelief::parseBakeLayout(v, s.city.layout) || s.city.layout == osgRelief::BakeLayout::Auto ||
            s.city.layout == osgRelief::BakeLayout::Frustum)
            throw std::runtime_error("--layout expects hull, box6, cube6 or box, got '" + v + "'");
    });
    cl.value("--depth-res", "<N>", "height texels per view side (default 128)", integer("--depth-res", 2, 8192, s.city.depthResolution));
    cl.value("--color-res", "<N>", "colour texels per view side (default 256)", integer("--color-res", 0, 8192, s.city.colorResolution));
    cl.value("--threshold", "<PX>", "ReliefLOD switch diameter in pixels (default 200)", number("--threshold", 0.0, 1e6, s.city.threshold));
    cl.value("--cross-fade", "<B>", "dithered cross-fade band, 0..0.95 (default 0)",
             number("--cross-fade", 0.0, 0.95, s.city.crossFadeBand));
    cl.value("--method", "<M>", "binary, exact, robust, analytic, maxmip (default maxmip)", [&](const std::string& v) {
        if (!osgRelief::parseMethod(v, s.method))
            throw std::runtime_error("--method expects binary, exact, robust, analytic or maxmip, got '" + v + "'");
    });
    cl.flag("--exact-depth", "imposters write the hit's depth", [&] { s.exactDepth = true; });
    cl.flag("--paged", "tiles through osg::PagedLOD and the DatabasePager", [&] { s.city.tileBlocks = std::max(s.city.tileBlocks, 4); });
    cl.value("--tile-blocks", "<N>", "blocks per tile side (default 4; wins over --paged's)",
             integer("--tile-blocks", 1, 1000, s.city.tileBlocks));
    cl.value("--page-range", "<M>", "tiles load within this distance in metres (default 1500)",
             number("--page-range", 1.0, 1e7, s.city.pageRange));
    cl.value("--max-tiles", "<N>", "the pager's target of tiles kept in memory (default: its own)",
             integer("--max-tiles", 1, 1000000, s.maxTiles));
    // Headless (no display needed; EGL)
    cl.flag("--headless", "render --frames frames along the path with no display (EGL), print per-frame statistics",
            [&] { s.headless = true; });
    cl.value("--frames", "<N>", "frames (default 60)", integer("--frames", 1, 100000, s.frames));
    cl.value("--out", "<FILE.png>", "the last frame (default city.png)", text(s.out));
    cl.value("--path", "<FILE>", "an osg::AnimationPath (osgviewer's 'z' recording) to follow", text(s.pathFile));
    cl.value("--width", "<W>", "headless width (default 1280)", integer("--width", 16, 16384, s.width));
    cl.value("--height", "<H>", "headless height (default 720)", integer("--height", 16, 16384, s.height));
    cl.value("--mode", "<auto|mesh|imposter>", "the ReliefLOD global override", [&](const std::string& v) {
        if (v != "auto" && v != "mesh" && v != "imposter")
            throw std::runtime_error("--mode expects auto, mesh or imposter, got '" + v + "'");
        s.mode = v;
    });
    cl.flag("--show-choice", "tint buildings: mesh red, imposter green", [&] { s.showChoice = true; });
    cl.value("--views", "<N>",
             "headless: N views (1-4) of one city in a CompositeViewer with a cull thread per camera and a draw thread per context "
             "(the threading test)",
             integer("--views", 1, 4, s.views));
    cl.value("--memory-cycles", "<N>",
             "fly the path out and back N times (paged cities load and expire tiles) and print the resident memory after each cycle "
             "and the peak",
             integer("--memory-cycles", 1, 100000, s.memoryCycles));
    cl.value("--max-growth", "<PCT>",
             "with --memory-cycles: fail if the last cycle ends more than PCT% above the second (the first fills caches)",
             number("--max-growth", 0.0, 1000.0, s.maxGrowth));
    // Benchmark
    cl.flag("--bench",
            "the path for auto, always-mesh and always-imposter: frame times, triangles, and auto's image error against always-mesh",
            [&] { s.bench = s.headless = true; });
    cl.value("--markdown", "<FILE>", "the benchmark table as markdown", text(s.markdown));
    cl.value("--csv", "<FILE>", "the benchmark table as CSV", text(s.csv));
    cl.value("--supersample", "<N>",
             "a second pass at N x N samples per pixel, box-filtered (default 2; 1: one sample only): without it the mesh reference "
             "itself aliases",
             integer("--supersample", 1, 4, s.supersample));
    std::vector<std::string> positional;
    if (!cl.parse(argc, argv, positional, error)) return false;
    if (cl.helpAsked())
    {
        cl.writeHelp(std::cout);
        std::exit(0);
    }
    if (!positional.empty())
    {
        error = "unexpected argument '" + positional.front() + "' (--help lists the options)";
        return false;
    }
    return true;
}

// A progress bar on a terminal, a line per step otherwise.
void progress(int done, int total, int cached)
{
    static const bool tty = isatty(2);
    const int width = 30, filled = total > 0 ? done * width / total : width;
    if (tty)
    {
        std::cerr << "\r  baking archetypes [" << std::string(std::size_t(filled), '#') << std::string(std::size_t(width - filled), '.')
                  << "] " << done << "/" << total << " (" << cached << " from cache)" << (done == total ? "\n" : "") << std::flush;
    }
    else std::cerr << "  baking archetypes: " << done << "/" << total << " (" << cached << " from cache)\n";
}

void applyImposterSettings(City& city, const Settings& s)
{
    for (Archetype& a : city.archetypes)
    {
        a.imposter->setMethod(s.method);
        a.imposter->setExactDepth(s.exactDepth);
    }
}

ReliefLOD::Override overrideOf(const std::string& mode)
{
    return mode == "mesh"    ? ReliefLOD::Override::AlwaysMesh
        : mode == "imposter" ? ReliefLOD::Override::AlwaysImposter
                             : ReliefLOD::Override::Automatic;
}

// The scene: the city under a sun (light 0, directional) and a sky-coloured clear.
osg::ref_ptr<osg::Group> withSun(osg::Node* city)
{
    osg::ref_ptr<osg::Group> root = new osg::Group;
    osg::ref_ptr<osg::LightSource> sun = new osg::LightSource;
    sun->getLight()->setLightNum(0);
    sun->getLight()->setPosition(osg::Vec4(0.45f, -0.35f, 0.82f, 0.0f));
    sun->getLight()->setAmbient(osg::Vec4(0.25f, 0.25f, 0.27f, 1.0f));
    sun->getLight()->setDiffuse(osg::Vec4(0.8f, 0.78f, 0.72f, 1.0f));
    sun->setReferenceFrame(osg::LightSource::RELATIVE_RF); // a sun fixed in the world
    root->addChild(sun.get());
    root->addChild(city);
    // Lighting on, as the city's mesh program lights: the imposters follow the fixed-function
    // state in force (GL_LIGHTING, the enabled lights, the material), as a mesh would.
    root->getOrCreateStateSet()->setMode(GL_LIGHT0, osg::StateAttribute::ON);
    root->getOrCreateStateSet()->setMode(GL_LIGHTING, osg::StateAttribute::ON);
    return root;
}

const osg::Vec4 kSky(0.62f, 0.74f, 0.88f, 1.0f);

struct FrameStats
{
    double ms = 0.0;
    long meshes = 0, imposters = 0, triangles = 0;
};

// Headless rendering of a camera path into an image per frame.
class Headless
{
public:
    Headless(osgRelief::HeadlessContext* ctx, osg::Node* scene, int w, int h, const Settings& s) : _w(w), _h(h)
    {
        ctx->setUpViewer(_viewer, w, h);
        _image = new osg::Image;
        _image->allocateImage(w, h, 1, GL_RGBA, GL_UNSIGNED_BYTE);
        osg::Camera* cam = _viewer.getCamera();
        cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        // (OSG 3.6 does not multisample an image attachment: the benchmark supersamples instead.)
        cam->attach(osg::Camera::COLOR_BUFFER, _image.get());
        cam->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
        cam->setClearColor(kSky);
        cam->setProjectionMatrixAsPerspective(60.0, double(w) / h, 2.0, 6000.0);
        cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        _viewer.setLightingMode(osg::View::NO_LIGHT);
        _viewer.setSceneData(scene);
        if (s.maxTiles > 0) _viewer.getDatabasePager()->setTargetMaximumNumberOfPageLOD(unsigned(s.maxTiles));
        _viewer.realize();
    }
    FrameStats frame(const CameraPose& pose, City& city)
    {
        _viewer.getCamera()->setViewMatrixAsLookAt(pose.eye, pose.centre, pose.up);
        city.counters->reset();
        const auto t0 = std::chrono::steady_clock::now();
        _viewer.frame();
        FrameStats f;
        f.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        f.meshes = city.counters->meshes;
        f.imposters = city.counters->imposters;
        f.triangles = city.counters->triangles;
        return f;
    }
    // Lets the pager finish loading what the current view asks for (paged cities).
    void settle(const CameraPose& pose, City& city)
    {
        osgDB::DatabasePager* pager = _viewer.getDatabasePager();
        for (int k = 0; k < 400; ++k)
        {
            frame(pose, city);
            if (pager->getFileRequestListSize() == 0 && pager->getDataToMergeListSize() == 0 && k > 2) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
    }
    // RGB rows from the top.
    std::vector<unsigned char> pixels() const
    {
        std::vector<unsigned char> p(std::size_t(_w) * _h * 3);
        for (int y = 0; y < _h; ++y)
            for (int x = 0; x < _w; ++x)
            {
                const unsigned char* q = _image->data(x, _h - 1 - y);
                std::copy(q, q + 3, &p[(std::size_t(y) * _w + x) * 3]);
            }
        return p;
    }
    osgViewer::Viewer& viewer() { return _viewer; }

private:
    osgViewer::Viewer _viewer;
    osg::ref_ptr<osg::Image> _image;
    int _w, _h;
};

std::vector<CameraPose> loadPath(const Settings& s, const City& city, std::string& error)
{
    if (s.pathFile.empty()) return cityPath(city.layout, s.frames);
    std::ifstream in(s.pathFile);
    if (!in)
    {
        error = s.pathFile + ": cannot be opened";
        return {};
    }
    osg::ref_ptr<osg::AnimationPath> path = new osg::AnimationPath;
    path->read(in);
    if (path->empty())
    {
        error = s.pathFile + ": no control points (expected lines of 'time x y z qx qy qz qw')";
        return {};
    }
    std::vector<CameraPose> poses;
    for (int k = 0; k < s.frames; ++k)
    {
        const double t = path->getFirstTime() + (path->getPeriod() * k) / std::max(1, s.frames - 1);
        osg::AnimationPath::ControlPoint cp;
        path->getInterpolatedControlPoint(t, cp);
        osg::Matrixd m;
        cp.getMatrix(m);
        CameraPose p;
        p.eye = m.getTrans();
        p.centre = p.eye + osg::Vec3d(0, 0, -1) * osg::Matrixd(m.getRotate()) * 100.0;
        p.up = osg::Vec3d(0, 1, 0) * osg::Matrixd(m.getRotate());
        poses.push_back(p);
    }
    return poses;
}

double percentile(std::vector<double> v, double q)
{
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, std::size_t(std::ceil(q * double(v.size())) - 1))];
}

// Image error of `a` against `b`: mean squared error over RGB, and the fraction of pixels where
// one shows the sky and the other does not.
void compare(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b, double& mse, double& mismatch)
{
    const unsigned char sky[3] = {static_cast<unsigned char>(std::lround(kSky.r() * 255)),
                                  static_cast<unsigned char>(std::lround(kSky.g() * 255)),
                                  static_cast<unsigned char>(std::lround(kSky.b() * 255))};
    double se = 0.0;
    std::size_t differ = 0;
    const std::size_t n = a.size() / 3;
    for (std::size_t i = 0; i < n; ++i)
    {
        bool skyA = true, skyB = true;
        for (int c = 0; c < 3; ++c)
        {
            const double d = double(a[i * 3 + c]) - double(b[i * 3 + c]);
            se += d * d;
            skyA = skyA && std::abs(int(a[i * 3 + c]) - sky[c]) <= 1;
            skyB = skyB && std::abs(int(b[i * 3 + c]) - sky[c]) <= 1;
        }
        differ += skyA != skyB;
    }
    mse = se / double(3 * n);
    mismatch = double(differ) / double(n);
}

double psnr(double mse) { return mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : std::numeric_limits<double>::infinity(); }

std::string machine() { return osgReliefExamples::machineDescription(); }

// Resident and peak resident memory of this process, in MiB (/proc/self/status).
std::pair<double, double> residentMiB()
{
    std::ifstream in("/proc/self/status");
    double rss = 0, peak = 0;
    for (std::string line; std::getline(in, line);)
    {
        if (line.rfind("VmRSS:", 0) == 0) rss = std::atof(line.c_str() + 6) / 1024.0;
        if (line.rfind("VmHWM:", 0) == 0) peak = std::atof(line.c_str() + 6) / 1024.0;
    }
    return {rss, peak};
}

// Out and back along the path, again and again: tiles load, expire and load again.
int runMemoryCycles(City& city, osg::Node* scene, const Settings& s, osgRelief::HeadlessContext* ctx)
{
    std::string error;
    const std::vector<CameraPose> path = loadPath(s, city, error);
    if (path.empty()) return fail(error);
    Headless h(ctx, scene, s.width, s.height, s);
    std::cout << "renderer: " << ctx->description() << "\n";
    std::vector<double> after;
    for (int c = 0; c < s.memoryCycles; ++c)
    {
        long imposters = 0, frames = 0;
        for (int dir = 0; dir < 2; ++dir)
            for (std::size_t k = 0; k < path.size(); ++k)
            {
                const CameraPose& pose = path[dir == 0 ? k : path.size() - 1 - k];
                if (s.city.tileBlocks > 0) h.settle(pose, city);
                imposters += h.frame(pose, city).imposters;
                ++frames;
            }
        const auto m = residentMiB();
        after.push_back(m.first);
        int loaded = 0, tiles = 0;
        for (unsigned k = 0; k < city.root->getNumChildren(); ++k)
            if (const osg::PagedLOD* tile = dynamic_cast<const osg::PagedLOD*>(city.root->getChild(k)))
            {
                ++tiles;
                loaded += tile->getNumChildren() > 0;
            }
        std::cout << std::fixed << std::setprecision(1) << "cycle " << c + 1 << ": resident " << m.first << " MiB, peak " << m.second
                  << " MiB, " << double(imposters) / double(frames) << " imposter buildings a frame, " << loaded << " of " << tiles
                  << " tiles in memory\n";
    }
    const auto m = residentMiB();
    std::cout << "city: " << city.layout.placements.size() << " buildings, " << s.memoryCycles << " cycles of " << 2 * path.size()
              << " frames: resident " << std::fixed << std::setprecision(1) << after.back() << " MiB at the end, peak " << m.second
              << " MiB\n";
    if (s.maxGrowth >= 0.0 && after.size() >= 3 && after.back() > after[1] * (1.0 + s.maxGrowth / 100.0))
        return fail("resident memory grew from " + std::to_string(after[1]) + " MiB after cycle 2 to " + std::to_string(after.back()) +
                    " MiB after cycle " + std::to_string(after.size()) + ", over the " + std::to_string(s.maxGrowth) + "% allowed");
    return 0;
}

// Several views of one city, each its own window and context, culled and drawn on their own
// threads (CullThreadPerCameraDrawThreadPerContext): the views sit at different points of the
// path, so one ReliefLOD is seen at different sizes by different threads in the same frame.
int runViews(City& city, osg::Node* scene, const Settings& s, osgRelief::HeadlessContext* ctx)
{
    std::string error;
    const std::vector<CameraPose> path = loadPath(s, city, error);
    if (path.empty()) return fail(error);
    osgViewer::CompositeViewer viewer;
    viewer.setThreadingModel(osgViewer::ViewerBase::CullThreadPerCameraDrawThreadPerContext);
    std::vector<osg::ref_ptr<osgViewer::View>> views;
    std::vector<osg::ref_ptr<osg::Image>> images;
    for (int k = 0; k < s.views; ++k)
    {
        osg::ref_ptr<osgViewer::View> view = new osgViewer::View;
        osg::Camera* cam = view->getCamera();
        if (!ctx->setUpCamera(*cam, s.width, s.height)) return fail("no window for view " + std::to_string(k + 1));
        osg::ref_ptr<osg::Image> image = new osg::Image;
        image->allocateImage(s.width, s.height, 1, GL_RGBA, GL_UNSIGNED_BYTE);
        cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
        cam->attach(osg::Camera::COLOR_BUFFER, image.get());
        cam->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
        cam->setClearColor(kSky);
        cam->setProjectionMatrixAsPerspective(60.0, double(s.width) / s.height, 2.0, 6000.0);
        cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        view->setLightingMode(osg::View::NO_LIGHT);
        view->setSceneData(scene);
        viewer.addView(view.get());
        views.push_back(view);
        images.push_back(image);
    }
    viewer.realize();
    std::cout << "renderer: " << ctx->description() << "\n";
    const auto start = std::chrono::steady_clock::now();
    long meshes = 0, imposters = 0; // culled in every view, all frames; the cull threads of a frame
        // are done with the counters once the next frame() begins
    for (int f = 0; f < s.frames; ++f)
    {
        for (int k = 0; k < s.views; ++k)
        {
            const CameraPose& p = path[(std::size_t(f) + std::size_t(k) * path.size() / std::size_t(s.views)) % path.size()];
            views[std::size_t(k)]->getCamera()->setViewMatrixAsLookAt(p.eye, p.centre, p.up);
        }
        meshes += city.counters->meshes;
        imposters += city.counters->imposters;
        city.counters->reset();
        viewer.frame();
    }
    viewer.stopThreading();
    meshes += city.counters->meshes;
    imposters += city.counters->imposters;
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "city: " << s.views << " views, " << s.frames << " frames on CullThreadPerCameraDrawThreadPerContext in " << std::fixed
              << std::setprecision(1) << seconds << " s; " << meshes << " buildings drawn as meshes, " << imposters << " as imposters\n";
    std::vector<unsigned char> pixels(std::size_t(s.width) * s.height * 3);
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x)
            std::copy(images[0]->data(x, s.height - 1 - y), images[0]->data(x, s.height - 1 - y) + 3,
                      &pixels[(std::size_t(y) * s.width + x) * 3]);
    return osgReliefExamples::writePng("osgreliefcity", s.out, s.width, s.height, 3, pixels) ? 0 : 1;
}

int runHeadless(City& city, osg::Node* scene, const Settings& s, osgRelief::HeadlessContext* ctx)
{
    std::string error;
    const std::vector<CameraPose> path = loadPath(s, city, error);
    if (path.empty()) return fail(error);
    Headless h(ctx, scene, s.width, s.height, s);
    ReliefLOD::setGlobalOverride(overrideOf(s.mode));
    city.setShowChoice(s.showChoice);
    std::cout << "renderer: " << ctx->description() << "\n";
    std::vector<double> times;
    FrameStats last;
    for (std::size_t k = 0; k < path.size(); ++k)
    {
        if (s.city.tileBlocks > 0) h.settle(path[k], city);
        last = h.frame(path[k], city);
        times.push_back(last.ms);
        std::cout << "frame " << std::setw(4) << k << ": " << std::fixed << std::setprecision(1) << std::setw(8) << last.ms << " ms, "
                  << last.meshes << " mesh, " << last.imposters << " imposter, " << last.triangles << " mesh triangles\n";
    }
    if (!osgReliefExamples::writePng("osgreliefcity", s.out, s.width, s.height, 3, h.pixels())) return 1;
    const double mean = std::accumulate(times.begin(), times.end(), 0.0) / double(times.size());
    std::cout << "city: " << city.layout.placements.size() << " buildings (" << city.archetypes.size() << " archetypes, " << city.baked
              << " baked, " << city.cached << " from cache), " << s.width << "x" << s.height << ", mode " << s.mode << ": frame "
              << std::setprecision(1) << mean << " ms mean (p95 " << percentile(times, 0.95) << "), last frame " << last.meshes
              << " mesh / " << last.imposters << " imposter, " << last.triangles << " triangles; wrote " << s.out << "\n";
    ReliefLOD::setGlobalOverride(ReliefLOD::Override::Automatic);
    return 0;
}

// Box filter of an image rendered at n x n samples per pixel down to w x h (RGB).
std::vector<unsigned char> downsample(const std::vector<unsigned char>& p, int w, int h, int n)
{
    if (n == 1) return p;
    std::vector<unsigned char> out(std::size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
            {
                int sum = 0;
                for (int j = 0; j < n; ++j)
                    for (int i = 0; i < n; ++i) sum += p[((std::size_t(y) * n + j) * std::size_t(w) * n + std::size_t(x) * n + i) * 3 + c];
                out[(std::size_t(y) * w + x) * 3 + c] = static_cast<unsigned char>((sum + n * n / 2) / (n * n));
            }
    return out;
}

int runBench(City& city, osg::Node* scene, const Settings& s, osgRelief::HeadlessContext* ctx)
{
    std::string error;
    const std::vector<CameraPose> path = loadPath(s, city, error);
    if (path.empty()) return fail(error);
    struct Row
    {
        int samples = 1;
        std::string mode;
        std::vector<double> ms;
        double triangles = 0, meshes = 0, imposters = 0;
        double mse = 0, mismatch = 0, worstPsnr = std::numeric_limits<double>::infinity();
        double mean() const { return std::accumulate(ms.begin(), ms.end(), 0.0) / double(ms.size()); }
    };
    std::vector<Row> rows;
    std::vector<unsigned char> last;
    // Two passes: one sample per pixel, and n x n supersampling (rendered at n times the size,
    // box-filtered, the filter's time not counted), the anti-aliasing a user would turn on.
    // Without it the reference itself aliases: the windows of distant meshes are a pixel or less.
    std::vector<int> levels{1};
    if (s.supersample > 1) levels.push_back(s.supersample);
    for (int n : levels)
    {
        Headless h(ctx, scene, s.width * n, s.height * n, s);
        // Sizes in output pixels: ReliefLOD divides the projected size by the LOD scale.
        h.viewer().getCamera()->setLODScale(float(n));
        std::vector<std::vector<unsigned char>> meshImages;
        // Always-mesh first: its frames are the reference.
        for (const std::string mode : {"mesh", "auto", "imposter"})
        {
            Row r;
            r.samples = n;
            r.mode = mode;
            ReliefLOD::setGlobalOverride(overrideOf(mode));
            for (int warm = 0; warm < 2; ++warm) h.frame(path.front(), city);
            for (std::size_t k = 0; k < path.size(); ++k)
            {
                if (s.city.tileBlocks > 0) h.settle(path[k], city);
                const FrameStats f = h.frame(path[k], city);
                r.ms.push_back(f.ms);
                r.triangles += double(f.triangles) / double(path.size());
                r.meshes += double(f.meshes) / double(path.size());
                r.imposters += double(f.imposters) / double(path.size());
                std::vector<unsigned char> image = downsample(h.pixels(), s.width, s.height, n);
                if (mode == "mesh") meshImages.push_back(image);
                else
                {
                    double mse, mismatch;
                    compare(image, meshImages[k], mse, mismatch);
                    r.mse += mse / double(path.size());
                    r.mismatch += mismatch / double(path.size());
                    r.worstPsnr = std::min(r.worstPsnr, psnr(mse));
                }
                if (mode == "auto" && k + 1 == path.size()) last = image;
            }
            std::cerr << "  " << mode << ", " << n << "x" << n << " samples: " << path.size() << " frames done\n";
            rows.push_back(r);
        }
    }
    ReliefLOD::setGlobalOverride(ReliefLOD::Override::Automatic);

    std::ostringstream md;
    md << "City benchmark: " << city.layout.placements.size() << " buildings of " << city.archetypes.size() << " archetypes, "
       << path.size() << " frames along the fixed path at " << s.width << "x" << s.height << ", threshold " << s.city.threshold
       << " px, imposters " << osgRelief::methodName(s.method) << " at " << s.city.depthResolution << "^2 (colour "
       << s.city.colorResolution << "^2, " << osgRelief::bakeLayoutName(s.city.layout) << "). Renderer: " << ctx->description()
       << ". Machine: " << machine()
       << ". Frame time: the wall time of one viewer frame, the read-back included; with n x n samples the frame is rendered at "
       << "n times the size and box-filtered (filter not timed). Image error: each mode's frame against always-mesh's frame at "
       << "the same sampling.\n\n";
    md << "| samples | mode | mean ms | p95 ms | vs mesh | mesh buildings | imposter buildings | mesh triangles | PSNR vs mesh (mean / worst frame) | coverage mismatch |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|\n";
    std::ostringstream csv;
    {
        csv << "samples,mode,mean_ms,p95_ms,ratio_to_mesh,mesh_buildings,imposter_buildings,triangles,psnr_mean_db,psnr_worst_db,coverage_mismatch,renderer\n";
    }
    bool finite = true;
    std::ostringstream targets;
    targets << std::fixed;
    for (const Row& r : rows)
    {
        const Row& mesh = *std::find_if(rows.begin(), rows.end(), [&](const Row& q) { return q.samples == r.samples && q.mode == "mesh"; });
        const bool ref = r.mode == "mesh";
        md << std::fixed << std::setprecision(1) << "| " << r.samples << "x" << r.samples << " | " << r.mode << " | " << r.mean() << " | "
           << percentile(r.ms, 0.95) << " | " << std::setprecision(2) << r.mean() / mesh.mean() << " | " << std::setprecision(0) << r.meshes
           << " | " << r.imposters << " | " << r.triangles << " | ";
        if (ref) md << "(reference) | (reference) |\n";
        else
            md << std::setprecision(1) << psnr(r.mse) << " / " << r.worstPsnr << " dB | " << std::setprecision(2) << 100.0 * r.mismatch
               << "% |\n";
        csv << r.samples << "," << r.mode << "," << r.mean() << "," << percentile(r.ms, 0.95) << "," << r.mean() / mesh.mean() << ","
            << r.meshes << "," << r.imposters << "," << r.triangles << "," << (ref ? 0.0 : psnr(r.mse)) << "," << (ref ? 0.0 : r.worstPsnr)
            << "," << r.mismatch << ",\"" << ctx->description() << "\"\n";
        finite = finite && std::isfinite(r.mean()) && (ref || (std::isfinite(r.mismatch) && r.mse >= 0.0));
        if (r.mode == "auto")
            targets << std::setprecision(2) << "- " << r.samples << "x" << r.samples << " samples: frame time " << r.mean() / mesh.mean()
                    << "x always-mesh (target at most 0.5: " << (r.mean() <= 0.5 * mesh.mean() ? "met" : "NOT met") << "); colour PSNR "
                    << std::setprecision(1) << psnr(r.mse) << " dB (target at least 30: " << (psnr(r.mse) >= 30.0 ? "met" : "NOT met")
                    << ")\n";
    }
    md << "\nAutomatic ReliefLOD against always-mesh:\n" << targets.str();
    std::cout << md.str();
    if (!s.markdown.empty() && !osgReliefExamples::writeAtomically("osgreliefcity", s.markdown, md.str())) return 1;
    if (!s.csv.empty() && !osgReliefExamples::writeAtomically("osgreliefcity", s.csv, csv.str())) return 1;
    if (!s.out.empty() && !osgReliefExamples::writePng("osgreliefcity", s.out, s.width, s.height, 3, last)) return 1;
    return finite ? 0 : fail("a figure of the benchmark is not finite");
}

// Interactive: keys, legend and counts.
class Controls : public osgGA::GUIEventHandler
{
public:
    Controls(City& city, Settings& s, osgText::Text* legend, osgViewer::Viewer& viewer)
        : _city(city), _s(s), _legend(legend), _viewer(viewer)
    {
        update();
    }

    bool handle(const osgGA::GUIEventAdapter& ea, osgGA::GUIActionAdapter&) override
    {
        if (ea.getEventType() == osgGA::GUIEventAdapter::FRAME)
        {
            update(); // the counts of the frame just drawn (the text is only re-laid out when it changes)
            _city.counters->reset();
            return false;
        }
        if (ea.getEventType() != osgGA::GUIEventAdapter::KEYDOWN) return false;
        switch (ea.getKey())
        {
        case 'm':
            _s.method = osgRelief::Method((int(_s.method) + 1) % 5);
            applyImposterSettings(_city, _s);
            break;
        case 'o':
            _s.mode = _s.mode == "auto" ? "mesh" : _s.mode == "mesh" ? "imposter" : "auto";
            ReliefLOD::setGlobalOverride(overrideOf(_s.mode));
            break;
        case 't':
            _s.showChoice = !_s.showChoice;
            _city.setShowChoice(_s.showChoice);
            break;
        case '+':
        case '=': setThreshold(_s.city.threshold * 1.25); break;
        case '-': setThreshold(_s.city.threshold / 1.25); break;
        case 'e':
            _s.exactDepth = !_s.exactDepth;
            applyImposterSettings(_city, _s);
            break;
        case 'c':
            _s.city.crossFadeBand = _s.city.crossFadeBand > 0.0 ? 0.0 : 0.2;
            for (auto& l : _city.lods) l->setCrossFadeBand(_s.city.crossFadeBand);
            break;
        default: return false;
        }
        update();
        return true;
    }

    // osgViewer's help screen ([h]) lists these beside its own.
    void getUsage(osg::ApplicationUsage& usage) const override
    {
        usage.addKeyboardMouseBinding("o", "osgRelief: mode (automatic, always mesh, always imposter)");
        usage.addKeyboardMouseBinding("m", "osgRelief: next intersection method");
        usage.addKeyboardMouseBinding("+", "osgRelief: switch threshold x1.25");
        usage.addKeyboardMouseBinding("-", "osgRelief: switch threshold /1.25");
        usage.addKeyboardMouseBinding("t", "osgRelief: tint each building by what draws it");
        usage.addKeyboardMouseBinding("e", "osgRelief: exact depth on/off");
        usage.addKeyboardMouseBinding("c", "osgRelief: cross-fade on/off");
        usage.addKeyboardMouseBinding("p", "osgRelief: write what is on screen to osgreliefcity-N.png");
    }

private:
    void setThreshold(double t)
    {
        _s.city.threshold = t;
        for (auto& l : _city.lods) l->setThreshold(t);
    }
    void update()
    {
        std::ostringstream t;
        t << "osgRelief city: " << _city.layout.placements.size() << " buildings\n"
          << "mesh " << _city.counters->meshes << "   imposter " << _city.counters->imposters << "   triangles "
          << _city.counters->triangles << "\n"
          << "[o] mode " << _s.mode << "   [m] method " << osgRelief::methodName(_s.method) << "   [+/-] threshold "
          << int(_s.city.threshold) << " px\n"
          << "[t] tint by choice " << (_s.showChoice ? "on" : "off") << "   [e] exact depth " << (_s.exactDepth ? "on" : "off")
          << "   [c] cross-fade " << (_s.city.crossFadeBand > 0 ? "on" : "off") << "\n"
          << "[p] screenshot   [s] stats   [f] full screen   [1-4] manipulators   [h] help";
        if (t.str() != _shown)
        {
            _shown = t.str();
            _legend->setText(_shown);
        }
    }
    City& _city;
    Settings& _s;
    osg::ref_ptr<osgText::Text> _legend;
    osgViewer::Viewer& _viewer;
    std::string _shown;
};

// [p]: what was on screen, read back after the frame is drawn (ScreenCaptureHandler's final-draw
// callback), written beside the working directory's others under a new number, and said where.
class WritePicture : public osgViewer::ScreenCaptureHandler::CaptureOperation
{
public:
    void operator()(const osg::Image& image, const unsigned int) override
    {
        namespace fs = std::filesystem;
        fs::path name;
        do name = fs::absolute("osgreliefcity-" + std::to_string(++_shots) + ".png");
        while (fs::exists(name));
        const fs::path tmp = name.string() + ".tmp.png";
        std::error_code ec;
        if (osgDB::writeImageFile(image, tmp.string()) && (fs::rename(tmp, name, ec), !ec))
            std::cout << "osgreliefcity: wrote " << name.string() << " (" << image.s() << "x" << image.t() << ", what was on screen)"
                      << std::endl;
        else
        {
            fs::remove(tmp, ec);
            std::cerr << "osgreliefcity: could not write " << name.string() << " (is OSG's png plugin installed?)" << std::endl;
        }
    }

private:
    int _shots = 0;
};

int runInteractive(City& city, osg::Node* scene, Settings& s)
{
    osgViewer::Viewer viewer;
    osg::ref_ptr<osg::Group> root = new osg::Group;
    root->addChild(scene);
    // The legend, on a HUD camera.
    osg::ref_ptr<osg::Camera> hud = new osg::Camera;
    hud->setReferenceFrame(osg::Transform::ABSOLUTE_RF);
    hud->setProjectionMatrixAsOrtho2D(0, 1280, 0, 720);
    hud->setViewMatrix(osg::Matrix::identity());
    hud->setClearMask(GL_DEPTH_BUFFER_BIT);
    hud->setRenderOrder(osg::Camera::POST_RENDER);
    hud->setAllowEventFocus(false);
    osg::ref_ptr<osgText::Text> legend = new osgText::Text;
    legend->setCharacterSize(16.0f);
    legend->setPosition(osg::Vec3(12, 100, 0));
    legend->setColor(osg::Vec4(1.0f, 1.0f, 1.0f, 1.0f));
    legend->setBackdropType(osgText::Text::OUTLINE);
    legend->setBackdropColor(osg::Vec4(0.0f, 0.0f, 0.0f, 1.0f));
    osg::ref_ptr<osg::Geode> g = new osg::Geode;
    g->addDrawable(legend.get());
    g->getOrCreateStateSet()->setMode(GL_LIGHTING, osg::StateAttribute::OFF);
    hud->addChild(g.get());
    root->addChild(hud.get());
    viewer.setSceneData(root.get());
    viewer.getCamera()->setClearColor(kSky);
    viewer.setLightingMode(osg::View::NO_LIGHT);
    osg::ref_ptr<osgGA::KeySwitchMatrixManipulator> manip = new osgGA::KeySwitchMatrixManipulator;
    manip->addMatrixManipulator('1', "Trackball", new osgGA::TrackballManipulator);
    manip->addMatrixManipulator('2', "Flight", new osgGA::FlightManipulator);
    manip->addMatrixManipulator('3', "Drive", new osgGA::DriveManipulator);
    manip->addMatrixManipulator('4', "Terrain", new osgGA::TerrainManipulator);
    viewer.setCameraManipulator(manip.get());
    viewer.addEventHandler(new osgViewer::StatsHandler);
    viewer.addEventHandler(new osgViewer::HelpHandler);
    viewer.addEventHandler(new osgViewer::WindowSizeHandler); // [f] full screen
    osg::ref_ptr<osgViewer::ScreenCaptureHandler> capture = new osgViewer::ScreenCaptureHandler(new WritePicture);
    capture->setKeyEventTakeScreenShot('p');
    capture->setKeyEventToggleContinuousCapture(0); // no key: a picture per frame is not what [p] promises
    viewer.addEventHandler(capture.get());
    viewer.addEventHandler(new Controls(city, s, legend.get(), viewer));
    if (s.maxTiles > 0) viewer.getDatabasePager()->setTargetMaximumNumberOfPageLOD(unsigned(s.maxTiles));
    viewer.setUpViewInWindow(40, 40, s.width, s.height);
    viewer.realize();
    if (!viewer.isRealized()) return fail("no window could be opened (use --headless where there is no display)");
    const CameraPose start = cityPath(city.layout, 2).front();
    manip->setHomePosition(start.eye, start.centre, start.up);
    viewer.home();
    return viewer.run();
}

}

int main(int argc, char** argv)
{
    Settings s;
    std::string error;
    if (!parse(argc, argv, s, error)) return fail(error, 2);
    if (!s.headless && !std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY"))
    {
        std::cerr << "osgreliefcity: no display; rendering headless (--headless)\n";
        s.headless = true;
    }
    // The headless context first: the bake threads make their own, the headless viewer uses it.
    osg::ref_ptr<osgRelief::HeadlessContext> ctx;
    if (s.headless)
    {
        ctx = osgRelief::HeadlessContext::create(error);
        if (!ctx) return fail("no headless GL context: " + error);
    }
    s.city.progress = progress;
    std::cerr << "osgreliefcity: " << s.city.buildings << " buildings from " << s.city.archetypes << " archetypes"
              << (s.city.cacheDir.empty() ? std::string(", no cache") : ", cache " + s.city.cacheDir) << "\n";
    City city;
    const auto t0 = std::chrono::steady_clock::now();
    if (!buildCity(s.city, city, error)) return fail(error);
    long triangles = 0;
    for (const Archetype& a : city.archetypes) triangles += a.triangles;
    std::cerr << std::fixed << std::setprecision(1) << "osgreliefcity: archetypes " << triangles / long(city.archetypes.size())
              << " triangles on average; " << city.baked << " baked, " << city.cached << " from cache in " << city.bakeSeconds
              << " s; city ready in " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s\n";
    applyImposterSettings(city, s);
    osg::ref_ptr<osg::Group> scene = withSun(city.root.get());
    if (s.bench) return runBench(city, scene.get(), s, ctx.get());
    if (s.memoryCycles > 0 && s.headless) return runMemoryCycles(city, scene.get(), s, ctx.get());
    if (s.views > 1 && s.headless) return runViews(city, scene.get(), s, ctx.get());
    if (s.headless) return runHeadless(city, scene.get(), s, ctx.get());
    return runInteractive(city, scene.get(), s);
}
