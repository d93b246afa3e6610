// osgreliefcity: the procedural city, every building a ReliefLOD, or any scene osgDB reads (its
// objects wrapped by ReliefLODBuilder where it has no ReliefLODs of its own); interactive or headless.
//
//   osgreliefcity [SCENE] [--buildings N | --big] [--archetypes N] [--seed S] [--cache DIR | --no-cache]
//                 [--jobs N] [--layout L] [--depth-res N] [--color-res N] [--threshold PX] [--cross-fade B]
//                 [--method M] [--paged [--tile-blocks N] [--page-range M] [--max-tiles N]]
//   interactive (a display):   osgreliefcity [city options]
//   headless (EGL):            osgreliefcity --headless [--frames N] [--out city.png]
//                                            [--path camera.path] [--width W --height H]
//                                            [--mode auto|mesh|imposter] [--show-choice]
//   benchmark:                 osgreliefcity --bench [--frames N] [--markdown FILE] [--csv FILE]
//   the scene as a file:       osgreliefcity --export FILE.osgb; the path: --write-path FILE
#include "../common/CommandLine.h"
#include "../common/GpuTimer.h"
#include "../common/ReportIO.h"
#include "../common/SceneIO.h"
#include "../common/WritePng.h"

#include "City.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>
#include <osgRelief/ReliefLODBuilder>
#include <osgRelief/Version>

#include <osg/AnimationPath>
#include <osg/ComputeBoundsVisitor>
#include <osg/Material>
#include <osg/Geode>
#include <osg/LightSource>
#include <osg/PagedLOD>
#include <osgDB/DatabasePager>
#include <osgDB/ReadFile>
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
#include <set>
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
    std::string out = "city.png", pathFile, mode = "auto", markdown, csv, exportFile, writePathFile;
    std::string picturesDir; ///< --bench: the worst automatic frame per sampling, beside its mesh frame
    osgRelief::Method method = osgRelief::Method::MaxMip;
    std::string sceneFile;               ///< a scene to open instead of the procedural city
    bool wrap = true;                    ///< wrap a file scene's objects when it has no ReliefLODs
    unsigned minTriangles = 200;
    bool layoutGiven = false, depthResGiven = false, colorResGiven = false, thresholdGiven = false;
    bool tileBlocksGiven = false, pageRangeGiven = false;
    double tileSize = 0.0; ///< a scene's tiles with --paged (0: 20 median object radii)
};

// The options, read by osg::ArgumentParser and listed by osg::ApplicationUsage (CommandLine.h).
// False with `error` for a bad one; exits 0 after printing the list for --help.
bool parse(int& argc, char** argv, Settings& s, std::string& error)
{
    using osgReliefExamples::CommandLine;
    s.city.cacheDir = "osgrelief-city-cache";
    CommandLine cl("osgreliefcity", "osgreliefcity [SCENE] [options]",
                   "A procedural city of ReliefLODs over baked building archetypes, or SCENE (any file osgDB reads; its objects are wrapped "
                   "in ReliefLODs by ReliefLODBuilder, baked into --cache, unless it has ReliefLODs of its own): a window, or headless "
                   "frames and a benchmark. "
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
    cl.value("--layout", "<L>",
             "how the archetypes are baked: box6 (default), faces, hull, cube6, box; a scene's objects also auto (their default)",
             [&](const std::string& v) {
                 if (!osgRelief::parseBakeLayout(v, s.city.layout) || s.city.layout == osgRelief::BakeLayout::Frustum)
                     throw std::runtime_error("--layout expects auto, hull, box6, cube6 or box, got '" + v + "'");
                 s.layoutGiven = true;
             });
    cl.value("--hull-views", "<N>", "--layout hull: 6 (the box's faces), 10 (default: and four diagonals) or 18 views",
             [&](const std::string& v) { s.city.hullViews = CommandLine::hullViews("--hull-views", v); });
    cl.flag("--no-carve", "--layout hull and a scene's objects: no carve and no cover (cheaper to draw, thin parts wider)",
            [&] { s.city.carveResolution = 0; });
    cl.value("--depth-res", "<N>", "height texels per view side (default 128; a scene's objects: sized for --threshold, 512 at 200 px)", [&](const std::string& v) {
        s.city.depthResolution = CommandLine::integer("--depth-res", v, 2, 8192);
        s.depthResGiven = true;
    });
    cl.value("--color-res", "<N>", "colour texels per view side (default 256)", [&](const std::string& v) {
        s.city.colorResolution = CommandLine::integer("--color-res", v, 0, 8192);
        s.colorResGiven = true;
    });
    cl.value("--threshold", "<PX>", "ReliefLOD switch diameter in pixels (default 200; a scene's own ReliefLODs keep theirs unless given)",
             [&](const std::string& v) {
                 s.city.threshold = CommandLine::number("--threshold", v, 0.0, 1e6);
                 s.thresholdGiven = true;
             });
    // A scene from a file
    cl.value("--min-triangles", "<N>", "SCENE: objects with fewer triangles stay meshes (default 200)",
             [&](const std::string& v) { s.minTriangles = unsigned(CommandLine::integer("--min-triangles", v, 0, 1 << 30)); });
    cl.flag("--no-wrap", "SCENE: draw it as it is, even when it has no ReliefLODs", [&] { s.wrap = false; });
    cl.value("--export", "<FILE>", "write the scene shown (the city, or SCENE wrapped) where osgDB writes it (.osgb, .osgt), then go on",
             text(s.exportFile));
    cl.value("--write-path", "<FILE>", "write the camera path followed as an osg::AnimationPath (for --path on another scene)",
             text(s.writePathFile));
    cl.value("--cross-fade", "<B>", "dithered cross-fade band, 0..0.95 (default 0)",
             number("--cross-fade", 0.0, 0.95, s.city.crossFadeBand));
    cl.value("--method", "<M>", "binary, exact, robust, analytic, maxmip (default maxmip)", [&](const std::string& v) {
        if (!osgRelief::parseMethod(v, s.method))
            throw std::runtime_error("--method expects binary, exact, robust, analytic or maxmip, got '" + v + "'");
    });
    cl.flag("--exact-depth", "imposters write the hit's depth", [&] { s.exactDepth = true; });
    cl.flag("--paged", "tiles through osg::PagedLOD and the DatabasePager (the city's blocks, or SCENE's parts on a grid)", [&] { s.city.tileBlocks = std::max(s.city.tileBlocks, 4); });
    cl.value("--tile-blocks", "<N>", "blocks per tile side (default 4; wins over --paged's)", [&](const std::string& v) {
        s.city.tileBlocks = CommandLine::integer("--tile-blocks", v, 1, 1000);
        s.tileBlocksGiven = true;
    });
    cl.value("--tile-size", "<W>", "SCENE with --paged: tile side in scene units (default 20 median object radii, at least an eighth of the scene)",
             number("--tile-size", 1e-9, 1e12, s.tileSize));
    cl.value("--page-range", "<M>", "tiles load within this distance (default 1500 m; a scene: 60 median object radii, at least half the scene)",
             [&](const std::string& v) {
                 s.city.pageRange = CommandLine::number("--page-range", v, 1e-9, 1e12);
                 s.pageRangeGiven = true;
             });
    cl.value("--max-tiles", "<N>", "the pager's target of tiles kept in memory (default: its own)",
             integer("--max-tiles", 1, 1000000, s.maxTiles));
    // Headless (no display needed; EGL)
    cl.flag("--headless", "render --frames frames along the path with no display (EGL), print per-frame statistics",
            [&] { s.headless = true; });
    cl.value("--frames", "<N>", "frames (default 60)", integer("--frames", 1, 100000, s.frames));
    cl.value("--out", "<FILE.png>", "the last frame (default city.png)", text(s.out));
    cl.value("--pictures", "<DIR>",
             "--bench: write the frame where automatic differs most from always-mesh, per sampling, as mesh | auto | difference "
             "(x4) PNGs into DIR",
             text(s.picturesDir));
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
    if (positional.size() > 1)
    {
        error = "unexpected argument '" + positional[1] + "': one scene at most (--help lists the options)";
        return false;
    }
    if (!positional.empty()) s.sceneFile = positional.front();
    if (s.sceneFile.empty() && s.city.layout == osgRelief::BakeLayout::Auto)
    {
        error = "--layout auto is for a scene's objects; the city's archetypes take hull, box6, cube6 or box";
        return false;
    }
    if (!s.sceneFile.empty() && s.tileBlocksGiven)
    {
        error = "--tile-blocks sizes the procedural city's tiles; a scene's tiles are --tile-size wide";
        return false;
    }
    if (s.sceneFile.empty() && s.tileSize > 0.0)
    {
        error = "--tile-size sizes a scene's tiles; the procedural city's are --tile-blocks blocks wide";
        return false;
    }
    return true;
}

// What is shown: the procedural city, or a scene read from a file. The runs below see only this.
struct Shown
{
    City city;                    ///< the procedural city (unused for a file)
    bool fromFile = false;
    osg::ref_ptr<osg::Node> content; ///< what is drawn (the city's root, or the file's graph wrapped)
    std::vector<osg::ref_ptr<ReliefLOD>> lods;                          ///< every ReliefLOD (a paged city's: none)
    std::vector<osg::ref_ptr<osgRelief::ReliefImposter>> imposters;     ///< each once
    std::vector<osg::ref_ptr<osg::Node>> meshes;                        ///< each ReliefLOD mesh once (a file)
    std::vector<osg::ref_ptr<osg::PagedLOD>> pagedLODs;                 ///< a paged city's tiles, a file's PagedLODs
    std::shared_ptr<CityCounters> counters;
    long objects = 0;             ///< buildings, or the file's ReliefLODs
    std::string summary;          ///< one line: what, how many, baked or cached
    std::string imposterText;     ///< how the imposters were baked
    double nearPlane = 2.0, farPlane = 6000.0;
    osg::BoundingBoxd bounds;     ///< a file's
    double objectRadius = 25.0;   ///< a file's: the median ReliefLOD's bounding radius
    bool showChoice = false;
    bool tiledHere = false;       ///< tiles made by this program (--paged): not exported

    bool paged() const { return !pagedLODs.empty(); }

    /** The default path: the city's flight; over a file's scene, a descent from where all of it is
      * in view (its objects small) to about two object radii above its ground, looking a few radii
      * ahead (the nearest objects large), scaled by the scene's extent and its objects' median
      * radius. The scene's up is +z. */
    std::vector<CameraPose> path(int frames) const
    {
        if (!fromFile) return cityPath(city.layout, frames);
        const double r = objectRadius;
        const osg::Vec3d c((bounds.xMin() + bounds.xMax()) / 2, (bounds.yMin() + bounds.yMax()) / 2, bounds.zMin());
        const double half = 0.5 * osg::Vec2d(bounds.xMax() - bounds.xMin(), bounds.yMax() - bounds.yMin()).length();
        osg::Vec3d u(bounds.xMax() - bounds.xMin(), bounds.yMax() - bounds.yMin(), 0.0);
        if (u.normalize() == 0.0) u.set(1.0, 0.0, 0.0);
        const osg::Vec3d up(0, 0, 1);
        const osg::Vec3d eye0 = c - u * (half + 6.0 * r) + up * (0.5 * half + 3.0 * r), look0 = c;
        const osg::Vec3d eye1 = c - u * (0.3 * half) + up * (2.2 * r), look1 = c - u * (0.3 * half) + u * (5.0 * r);
        std::vector<CameraPose> out;
        for (int k = 0; k < frames; ++k)
        {
            const double t = frames > 1 ? double(k) / (frames - 1) : 0.0;
            CameraPose p;
            p.eye = eye0 + (eye1 - eye0) * t;
            p.centre = look0 + (look1 - look0) * t;
            out.push_back(p);
        }
        return out;
    }

    /** Tint each object by what draws it: mesh red, imposter green. */
    void setShowChoice(bool show)
    {
        showChoice = show;
        if (!fromFile) return city.setShowChoice(show);
        // A file's meshes draw through their own state: a material override tints them (their
        // textures still modulate it), the uniform tints a mesh program that reads osgRelief_tint.
        for (auto& m : meshes)
        {
            osg::StateSet* ss = m->getOrCreateStateSet();
            if (show)
            {
                osg::ref_ptr<osg::Material> red = new osg::Material;
                red->setColorMode(osg::Material::OFF);
                red->setAmbient(osg::Material::FRONT_AND_BACK, osg::Vec4(0.5f, 0.12f, 0.1f, 1.0f));
                red->setDiffuse(osg::Material::FRONT_AND_BACK, osg::Vec4(1.0f, 0.25f, 0.2f, 1.0f));
                ss->setAttributeAndModes(red.get(), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE | osg::StateAttribute::PROTECTED);
                ss->addUniform(new osg::Uniform("osgRelief_tint", osg::Vec4(1.0f, 0.35f, 0.3f, 1.0f)), osg::StateAttribute::PROTECTED);
            }
            else
            {
                ss->removeAttribute(osg::StateAttribute::MATERIAL);
                ss->removeUniform("osgRelief_tint");
            }
        }
        for (auto& i : imposters)
            i->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_tint", show ? osg::Vec4(0.35f, 1.0f, 0.4f, 1.0f) : osg::Vec4(1, 1, 1, 1)),
                                                 show ? osg::StateAttribute::PROTECTED : osg::StateAttribute::ON);
    }
};

void applyImposterSettings(Shown& shown, const Settings& s)
{
    for (auto& i : shown.imposters)
    {
        i->setMethod(s.method);
        i->setExactDepth(s.exactDepth);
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
    double gpuMs = -1.0; ///< GL_TIME_ELAPSED of the camera's drawing; -1 without timer queries
    long meshes = 0, imposters = 0, triangles = 0;
};

// Headless rendering of a camera path into an image per frame.
class Headless
{
public:
    Headless(osgRelief::HeadlessContext* ctx, osg::Node* scene, int w, int h, const Settings& s, const Shown& shown) : _w(w), _h(h)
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
        cam->setProjectionMatrixAsPerspective(60.0, double(w) / h, shown.nearPlane, shown.farPlane);
        cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        _viewer.setLightingMode(osg::View::NO_LIGHT);
        _viewer.setSceneData(scene);
        if (s.maxTiles > 0) _viewer.getDatabasePager()->setTargetMaximumNumberOfPageLOD(unsigned(s.maxTiles));
        _timer.attach(cam);
        _viewer.realize();
    }
    FrameStats frame(const CameraPose& pose, Shown& shown)
    {
        _viewer.getCamera()->setViewMatrixAsLookAt(pose.eye, pose.centre, pose.up);
        shown.counters->reset();
        const auto t0 = std::chrono::steady_clock::now();
        _viewer.frame();
        FrameStats f;
        f.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        f.gpuMs = _timer.lastMs;
        f.meshes = shown.counters->meshes;
        f.imposters = shown.counters->imposters;
        f.triangles = shown.counters->triangles;
        return f;
    }
    // Lets the pager finish loading what the current view asks for (paged cities).
    void settle(const CameraPose& pose, Shown& shown)
    {
        osgDB::DatabasePager* pager = _viewer.getDatabasePager();
        for (int k = 0; k < 400; ++k)
        {
            frame(pose, shown);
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
    osgReliefExamples::GpuTimer _timer;
};

std::vector<CameraPose> loadPath(const Settings& s, const Shown& shown, std::string& error)
{
    if (s.pathFile.empty()) return shown.path(s.frames);
    std::ifstream in(s.pathFile);
    if (!in)
    {
        error = s.pathFile + ": cannot be opened";
        return {};
    }
    osg::ref_ptr<osg::AnimationPath> path = new osg::AnimationPath;
    path->read(in);
    path->setLoopMode(osg::AnimationPath::NO_LOOPING); // the last frame at the last point, not back at the first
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

// Three frames of w x h side by side: a, b and their absolute difference amplified four times.
std::vector<unsigned char> sideBySide(const std::vector<unsigned char>& a, const std::vector<unsigned char>& b, int w, int h)
{
    std::vector<unsigned char> out(std::size_t(3) * w * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
            {
                const std::size_t i = (std::size_t(y) * w + x) * 3 + c, row = std::size_t(y) * 3 * w;
                out[(row + x) * 3 + c] = a[i];
                out[(row + w + x) * 3 + c] = b[i];
                out[(row + 2 * w + x) * 3 + c] = static_cast<unsigned char>(std::min(255, 4 * std::abs(int(a[i]) - int(b[i]))));
            }
    return out;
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
int runMemoryCycles(Shown& shown, osg::Node* scene, const Settings& s, osgRelief::HeadlessContext* ctx)
{
    std::string error;
    const std::vector<CameraPose> path = loadPath(s, shown, error);
    if (path.empty()) return fail(error);
    Headless h(ctx, scene, s.width, s.height, s, shown);
    std::cout << "renderer: " << ctx->description() << "\n";
    std::vector<double> after;
    for (int c = 0; c < s.memoryCycles; ++c)
    {
        long imposters = 0, frames = 0;
        for (int dir = 0; dir < 2; ++dir)
            for (std::size_t k = 0; k < path.size(); ++k)
            {
                const CameraPose& pose = path[dir == 0 ? k : path.size() - 1 - k];
                if (shown.paged()) h.settle(pose, shown);
                imposters += h.frame(pose, shown).imposters;
                ++frames;
            }
        const auto m = residentMiB();
        after.push_back(m.first);
        int loaded = 0, tiles = 0;
        for (const auto& tile : shown.pagedLODs)
        {
            ++tiles;
            loaded += tile->getNumChildren() > 0;
        }
        std::cout << std::fixed << std::setprecision(1) << "cycle " << c + 1 << ": resident " << m.first << " MiB, peak " << m.second
                  << " MiB, " << double(imposters) / double(frames) << (shown.fromFile ? " imposter objects" : " imposter buildings") << " a frame, " << loaded << " of " << tiles
                  << " tiles in memory\n";
    }
    const auto m = residentMiB();
    std::cout << (shown.fromFile ? "scene: " : "city: ") << shown.summary << ", " << s.memoryCycles << " cycles of " << 2 * path.size()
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
int runViews(Shown& shown, osg::Node* scene, const Settings& s, osgRelief::HeadlessContext* ctx)
{
    std::string error;
    const std::vector<CameraPose> path = loadPath(s, shown, error);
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
        cam->setProjectionMatrixAsPerspective(60.0, double(s.width) / s.height, shown.nearPlane, shown.farPlane);
        cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
        view->setLightingMode(osg::View::NO_LIGHT);
        view->setSceneData(scene);
        viewer.addView(view.get());
        views.push_back(view);
        images.push_back(image);
    }
    // Every bound settled here, before the cull threads start: two of them finding a node's bound
    // dirty would both compute it (osg::Node::getBound is lazy and unguarded).
    scene->getBound();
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
        meshes += shown.counters->meshes;
        imposters += shown.counters->imposters;
        shown.counters->reset();
        viewer.frame();
    }
    viewer.stopThreading();
    meshes += shown.counters->meshes;
    imposters += shown.counters->imposters;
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

int runHeadless(Shown& shown, osg::Node* scene, const Settings& s, osgRelief::HeadlessContext* ctx)
{
    std::string error;
    const std::vector<CameraPose> path = loadPath(s, shown, error);
    if (path.empty()) return fail(error);
    Headless h(ctx, scene, s.width, s.height, s, shown);
    ReliefLOD::setGlobalOverride(overrideOf(s.mode));
    shown.setShowChoice(s.showChoice);
    std::cout << "renderer: " << ctx->description() << "\n";
    std::vector<double> times;
    FrameStats last;
    for (std::size_t k = 0; k < path.size(); ++k)
    {
        if (shown.paged()) h.settle(path[k], shown);
        last = h.frame(path[k], shown);
        times.push_back(last.ms);
        std::cout << "frame " << std::setw(4) << k << ": " << std::fixed << std::setprecision(1) << std::setw(8) << last.ms << " ms, "
                  << last.meshes << " mesh, " << last.imposters << " imposter, " << last.triangles << " mesh triangles\n";
    }
    if (!osgReliefExamples::writePng("osgreliefcity", s.out, s.width, s.height, 3, h.pixels())) return 1;
    const double mean = std::accumulate(times.begin(), times.end(), 0.0) / double(times.size());
    std::cout << (shown.fromFile ? "scene: " : "city: ") << shown.summary << ", " << s.width << "x" << s.height << ", mode " << s.mode << ": frame "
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

int runBench(Shown& shown, osg::Node* scene, const Settings& s, osgRelief::HeadlessContext* ctx)
{
    std::string error;
    const std::vector<CameraPose> path = loadPath(s, shown, error);
    if (path.empty()) return fail(error);
    struct Row
    {
        int samples = 1;
        std::string mode;
        std::vector<double> ms, gpuMs;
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
        Headless h(ctx, scene, s.width * n, s.height * n, s, shown);
        // Sizes in output pixels: ReliefLOD divides the projected size by the LOD scale.
        h.viewer().getCamera()->setLODScale(float(n));
        std::vector<std::vector<unsigned char>> meshImages;
        double worstMse = -1.0;
        std::vector<unsigned char> worstPicture;
        // Always-mesh first: its frames are the reference.
        for (const std::string mode : {"mesh", "auto", "imposter"})
        {
            Row r;
            r.samples = n;
            r.mode = mode;
            ReliefLOD::setGlobalOverride(overrideOf(mode));
            for (int warm = 0; warm < 2; ++warm) h.frame(path.front(), shown);
            for (std::size_t k = 0; k < path.size(); ++k)
            {
                if (shown.paged()) h.settle(path[k], shown);
                const FrameStats f = h.frame(path[k], shown);
                r.ms.push_back(f.ms);
                r.gpuMs.push_back(f.gpuMs);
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
                    if (mode == "auto" && !s.picturesDir.empty() && mse > worstMse)
                    {
                        worstMse = mse;
                        worstPicture = sideBySide(meshImages[k], image, s.width, s.height);
                    }
                }
                if (mode == "auto" && k + 1 == path.size()) last = image;
            }
            std::cerr << "  " << mode << ", " << n << "x" << n << " samples: " << path.size() << " frames done\n";
            rows.push_back(r);
        }
        if (!worstPicture.empty())
        {
            const std::string file =
                (std::filesystem::path(s.picturesDir) / ("auto-worst-" + std::to_string(n) + "x" + std::to_string(n) + ".png")).string();
            if (!osgReliefExamples::writePng("osgreliefcity", file, 3 * s.width, s.height, 3, worstPicture)) return 1;
            std::cerr << "  wrote " << file << " (mesh | auto | difference x4, " << std::fixed << std::setprecision(1) << psnr(worstMse)
                      << " dB)\n";
        }
    }
    ReliefLOD::setGlobalOverride(ReliefLOD::Override::Automatic);

    std::ostringstream md;
    md << (shown.fromFile ? "Scene benchmark: " : "City benchmark: ") << shown.summary << "; " << path.size() << " frames along "
       << (s.pathFile.empty() ? "the fixed path" : s.pathFile) << " at " << s.width << "x" << s.height << ", threshold "
       << (shown.fromFile && !s.thresholdGiven && shown.lods.size() ? shown.lods.front()->getThreshold() : s.city.threshold)
       << " px, imposters " << osgRelief::methodName(s.method) << " " << shown.imposterText << ". Renderer: " << ctx->description()
       << ". Machine: " << machine()
       << ". Frame time: the wall time of one viewer frame, the read-back included; with n x n samples the frame is rendered at "
       << "n times the size and box-filtered (filter not timed). GPU ms: the camera's drawing by GL timer queries (on a CPU "
       << "rasterizer, the rasterizer's time). Image error: each mode's frame against always-mesh's frame at the same sampling.\n\n";
    // The mean GPU time of a row's frames; negative where the context has no timer queries.
    auto gpuMean = [](const Row& r) {
        double sum = 0.0;
        for (double g : r.gpuMs)
            if (g < 0.0) return -1.0;
            else sum += g;
        return r.gpuMs.empty() ? -1.0 : sum / double(r.gpuMs.size());
    };
    auto num1 = [](double v) {
        std::ostringstream o;
        o << std::fixed << std::setprecision(1) << v;
        return o.str();
    };
    md << "| samples | mode | mean ms | p95 ms | GPU ms | vs mesh | mesh objects | imposter objects | mesh triangles | PSNR vs mesh (mean / worst frame) | coverage mismatch |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::ostringstream csv;
    {
        csv << "samples,mode,mean_ms,p95_ms,gpu_mean_ms,ratio_to_mesh,mesh_objects,imposter_objects,triangles,psnr_mean_db,psnr_worst_db,coverage_mismatch,renderer\n";
    }
    bool finite = true;
    std::ostringstream targets;
    targets << std::fixed;
    for (const Row& r : rows)
    {
        const Row& mesh = *std::find_if(rows.begin(), rows.end(), [&](const Row& q) { return q.samples == r.samples && q.mode == "mesh"; });
        const bool ref = r.mode == "mesh";
        md << std::fixed << std::setprecision(1) << "| " << r.samples << "x" << r.samples << " | " << r.mode << " | " << r.mean() << " | "
           << percentile(r.ms, 0.95) << " | " << (gpuMean(r) >= 0.0 ? num1(gpuMean(r)) : std::string("n/a")) << " | "
           << std::setprecision(2) << r.mean() / mesh.mean() << " | " << std::setprecision(0) << r.meshes
           << " | " << r.imposters << " | " << r.triangles << " | ";
        if (ref) md << "(reference) | (reference) |\n";
        else
            md << std::setprecision(1) << psnr(r.mse) << " / " << r.worstPsnr << " dB | " << std::setprecision(2) << 100.0 * r.mismatch
               << "% |\n";
        csv << r.samples << "," << r.mode << "," << r.mean() << "," << percentile(r.ms, 0.95) << "," << gpuMean(r) << ","
            << r.mean() / mesh.mean() << ","
            << r.meshes << "," << r.imposters << "," << r.triangles << "," << (ref ? 0.0 : psnr(r.mse)) << "," << (ref ? 0.0 : r.worstPsnr)
            << "," << r.mismatch << ",\"" << ctx->description() << "\"\n";
        finite = finite && std::isfinite(r.mean()) && (ref || (std::isfinite(r.mismatch) && r.mse >= 0.0));
        if (r.mode == "auto")
            targets << std::setprecision(2) << "- " << r.samples << "x" << r.samples << " samples: frame time " << r.mean() / mesh.mean()
                    << "x always-mesh (target at most 0.4: " << (r.mean() <= 0.4 * mesh.mean() ? "met" : "NOT met") << "); colour PSNR "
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
    Controls(Shown& shown, Settings& s, osgText::Text* legend, osgViewer::Viewer& viewer)
        : _shown(shown), _s(s), _legend(legend), _viewer(viewer)
    {
        update();
    }

    bool handle(const osgGA::GUIEventAdapter& ea, osgGA::GUIActionAdapter&) override
    {
        if (ea.getEventType() == osgGA::GUIEventAdapter::FRAME)
        {
            update(); // the counts of the frame just drawn (the text is only re-laid out when it changes)
            _shown.counters->reset();
            return false;
        }
        if (ea.getEventType() != osgGA::GUIEventAdapter::KEYDOWN) return false;
        switch (ea.getKey())
        {
        case 'm':
            _s.method = osgRelief::Method((int(_s.method) + 1) % 5);
            applyImposterSettings(_shown, _s);
            break;
        case 'o':
            _s.mode = _s.mode == "auto" ? "mesh" : _s.mode == "mesh" ? "imposter" : "auto";
            ReliefLOD::setGlobalOverride(overrideOf(_s.mode));
            break;
        case 't':
            _s.showChoice = !_s.showChoice;
            _shown.setShowChoice(_s.showChoice);
            break;
        case '+':
        case '=': setThreshold(_s.city.threshold * 1.25); break;
        case '-': setThreshold(_s.city.threshold / 1.25); break;
        case 'e':
            _s.exactDepth = !_s.exactDepth;
            applyImposterSettings(_shown, _s);
            break;
        case 'c':
            _s.city.crossFadeBand = _s.city.crossFadeBand > 0.0 ? 0.0 : 0.2;
            for (auto& l : _shown.lods) l->setCrossFadeBand(_s.city.crossFadeBand);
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
        for (auto& l : _shown.lods) l->setThreshold(t);
    }
    void update()
    {
        std::ostringstream t;
        t << "osgRelief " << (_shown.fromFile ? "scene: " : "city: ") << _shown.summary << "\n"
          << "mesh " << _shown.counters->meshes << "   imposter " << _shown.counters->imposters << "   triangles "
          << _shown.counters->triangles << "\n"
          << "[o] mode " << _s.mode << "   [m] method " << osgRelief::methodName(_s.method) << "   [+/-] threshold "
          << int(_s.city.threshold) << " px\n"
          << "[t] tint by choice " << (_s.showChoice ? "on" : "off") << "   [e] exact depth " << (_s.exactDepth ? "on" : "off")
          << "   [c] cross-fade " << (_s.city.crossFadeBand > 0 ? "on" : "off") << "\n"
          << "[p] screenshot   [s] stats   [f] full screen   [1-4] manipulators   [h] help";
        if (t.str() != _legendText)
        {
            _legendText = t.str();
            _legend->setText(_legendText);
        }
    }
    Shown& _shown;
    Settings& _s;
    osg::ref_ptr<osgText::Text> _legend;
    osgViewer::Viewer& _viewer;
    std::string _legendText;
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

int runInteractive(Shown& shown, osg::Node* scene, Settings& s)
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
    viewer.addEventHandler(new Controls(shown, s, legend.get(), viewer));
    if (s.maxTiles > 0) viewer.getDatabasePager()->setTargetMaximumNumberOfPageLOD(unsigned(s.maxTiles));
    viewer.setUpViewInWindow(40, 40, s.width, s.height);
    viewer.realize();
    if (!viewer.isRealized()) return fail("no window could be opened (use --headless where there is no display)");
    const CameraPose start = shown.path(2).front();
    manip->setHomePosition(start.eye, start.centre, start.up);
    viewer.home();
    return viewer.run();
}

// The procedural city.
bool loadCity(const Settings& s, Shown& shown, std::string& error)
{
    CityOptions o = s.city;
    o.progress = osgReliefExamples::progressBar("baking archetypes");
    std::cerr << "osgreliefcity: " << o.buildings << " buildings from " << o.archetypes << " archetypes"
              << (o.cacheDir.empty() ? std::string(", no cache") : ", cache " + o.cacheDir) << "\n";
    City& city = shown.city;
    const auto t0 = std::chrono::steady_clock::now();
    if (!buildCity(o, city, error)) return false;
    long triangles = 0;
    for (const Archetype& a : city.archetypes) triangles += a.triangles;
    std::cerr << std::fixed << std::setprecision(1) << "osgreliefcity: archetypes " << triangles / long(city.archetypes.size())
              << " triangles on average; " << city.baked << " baked, " << city.cached << " from cache in " << city.bakeSeconds
              << " s; city ready in " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s\n";
    shown.content = city.root;
    shown.lods = city.lods;
    for (const Archetype& a : city.archetypes) shown.imposters.push_back(a.imposter);
    for (unsigned k = 0; k < city.root->getNumChildren(); ++k)
        if (osg::PagedLOD* tile = dynamic_cast<osg::PagedLOD*>(city.root->getChild(k))) shown.pagedLODs.push_back(tile);
    shown.counters = city.counters;
    shown.objects = long(city.layout.placements.size());
    shown.summary = std::to_string(shown.objects) + " buildings (" + std::to_string(city.archetypes.size()) + " archetypes, " +
                    std::to_string(city.baked) + " baked, " + std::to_string(city.cached) + " from cache)";
    shown.tiledHere = o.tileBlocks > 0;
    shown.imposterText = "at " + std::to_string(o.depthResolution) + "^2 (colour " + std::to_string(o.colorResolution) + "^2, " +
                         osgRelief::bakeLayoutName(o.layout) + ")";
    return true;
}

// The ReliefLODs of a graph (shared ones once per placement) and its PagedLODs.
struct FindLODs : osg::NodeVisitor
{
    FindLODs() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    std::vector<osg::ref_ptr<ReliefLOD>> lods;
    std::vector<osg::ref_ptr<osg::PagedLOD>> paged;
    void apply(osg::Group& g) override
    {
        if (ReliefLOD* l = dynamic_cast<ReliefLOD*>(&g)) lods.push_back(l);
        traverse(g);
    }
    void apply(osg::PagedLOD& p) override
    {
        paged.push_back(&p);
        traverse(p);
    }
};

// A scene from a file: read, its objects wrapped (unless it has ReliefLODs or --no-wrap), and
// what cull draws counted on each ReliefLOD's children.
bool loadScene(const Settings& s, Shown& shown, std::string& error)
{
    shown.fromFile = true;
    std::cerr << "osgreliefcity: reading " << s.sceneFile << "\n";
    osgDB::ReaderWriter::ReadResult rr = osgDB::Registry::instance()->readNode(s.sceneFile, osgDB::Registry::instance()->getOptions());
    if (!rr.validNode())
    {
        error = s.sceneFile + ": cannot read it" + (rr.message().empty() ? std::string(" (no osgDB plugin took it)") : ": " + rr.message());
        return false;
    }
    osg::ref_ptr<osg::Node> scene = rr.getNode();
    FindLODs found;
    scene->accept(found);
    std::string how;
    if (found.lods.empty() && s.wrap)
    {
        osgRelief::ReliefLODBuilderOptions o;
        if (s.layoutGiven) o.bake.layout = s.city.layout;
        if (s.depthResGiven) o.bake.depthResolution = s.city.depthResolution;
        if (s.colorResGiven) o.bake.colorResolution = s.city.colorResolution;
        o.bake.hullViews = s.city.hullViews;
        o.bake.carveResolution = s.city.carveResolution;
        o.bake.progress = nullptr;
        o.minTriangles = s.minTriangles;
        o.cacheDir = s.city.cacheDir;
        o.jobs = s.city.jobs;
        o.threshold = s.city.threshold;
        o.progress = osgReliefExamples::progressBar("objects");
        osgRelief::ReliefLODBuilderReport report;
        scene = osgRelief::ReliefLODBuilder(o).build(scene.get(), report, error);
        if (!scene) return false;
        std::cerr << report.text() << (o.cacheDir.empty() ? std::string("no cache") : "cache: " + o.cacheDir) << "\n";
        found.lods.clear();
        found.paged.clear();
        scene->accept(found);
        how = ", " + std::to_string(report.baked) + " baked, " + std::to_string(report.cached) + " from the cache, " +
              std::to_string(report.failed) + " failed";
        shown.imposterText = std::string("baked by ReliefLODBuilder (") + osgRelief::bakeLayoutName(o.bake.layout) + ", " +
                             std::to_string(o.bakeOptions().depthResolutionUsed()) + "^2, colour " + std::to_string(o.bake.colorResolution) + "^2)";
    }
    else
    {
        shown.imposterText = "as the file holds them";
        if (s.thresholdGiven)
            for (auto& l : found.lods) l->setThreshold(s.city.threshold);
    }
    shown.content = scene;
    shown.lods = found.lods;
    shown.pagedLODs = found.paged;
    shown.objects = long(found.lods.size());
    shown.counters = std::make_shared<CityCounters>();
    std::set<osg::Node*> seen;
    std::vector<double> radii;
    for (auto& l : shown.lods)
    {
        const osg::MatrixList world = l->getWorldMatrices();
        const double scale = world.empty() ? 1.0 : world.front().getScale().length() / std::sqrt(3.0);
        radii.push_back(l->getBound().radius() * scale);
        if (l->getNumChildren() < 2) continue;
        osg::Node* mesh = l->getChild(0);
        if (seen.insert(mesh).second)
        {
            mesh->addCullCallback(makeDrawCounter(shown.counters, true, long(countTriangles(*mesh))).get());
            shown.meshes.push_back(mesh);
        }
        osg::Node* imposter = l->getChild(1);
        if (seen.insert(imposter).second)
        {
            imposter->addCullCallback(makeDrawCounter(shown.counters, false, 0).get());
            if (auto* i = dynamic_cast<osgRelief::ReliefImposter*>(imposter)) shown.imposters.push_back(i);
        }
    }
    osg::ComputeBoundsVisitor cb;
    scene->accept(cb);
    if (!cb.getBoundingBox().valid())
    {
        error = s.sceneFile + ": the scene is empty (no bounds)";
        return false;
    }
    shown.bounds = osg::BoundingBoxd(cb.getBoundingBox()._min, cb.getBoundingBox()._max);
    const double diagonal = (shown.bounds._max - shown.bounds._min).length();
    if (!radii.empty())
    {
        std::nth_element(radii.begin(), radii.begin() + long(radii.size() / 2), radii.end());
        shown.objectRadius = radii[radii.size() / 2];
    }
    else shown.objectRadius = diagonal / 20.0;
    shown.nearPlane = std::max(1e-4 * diagonal, 0.08 * shown.objectRadius);
    shown.farPlane = 2.0 * diagonal + 40.0 * shown.objectRadius;
    shown.summary = osgDB::getSimpleFileName(s.sceneFile) + ": " + std::to_string(shown.objects) + " ReliefLODs (" +
                    std::to_string(shown.imposters.size()) + " imposters" + how + ")";
    if (s.city.tileBlocks > 0)
    {
        // --paged: the scene's parts on a grid of tiles, each a PagedLOD made from memory as the
        // pager asks, as the paged city's are.
        const double tile = s.tileSize > 0.0 ? s.tileSize : std::max(20.0 * shown.objectRadius, diagonal / 8.0);
        const double range = s.pageRangeGiven ? s.city.pageRange : std::max(60.0 * shown.objectRadius, diagonal / 2.0);
        int tiles = 0;
        osg::ref_ptr<osg::Group> paged = pageScene(scene.get(), tile, range, shown.city.tileData, tiles);
        if (!paged)
        {
            error = s.sceneFile + ": cannot page it (tile size " + std::to_string(tile) + ", page range " + std::to_string(range) + ")";
            return false;
        }
        shown.content = paged;
        shown.pagedLODs.clear();
        for (unsigned k = 0; k < paged->getNumChildren(); ++k)
            if (osg::PagedLOD* p = dynamic_cast<osg::PagedLOD*>(paged->getChild(k))) shown.pagedLODs.push_back(p);
        shown.tiledHere = true;
        std::ostringstream t;
        t << std::fixed << std::setprecision(tile < 10.0 ? 2 : 0) << ", paged in " << tiles << " tiles " << tile << " wide, loaded within "
          << range;
        shown.summary += t.str();
    }
    if (shown.lods.empty())
        std::cerr << "osgreliefcity: " << s.sceneFile << " has no ReliefLODs" << (s.wrap ? " and no object worth one" : "")
                  << "; it is drawn as it is\n";
    return true;
}

// --export: the scene shown, without this program's draw counters, where osgDB writes it.
bool exportScene(Shown& shown, const std::string& file, std::string& error)
{
    if (shown.tiledHere)
    {
        error = file + ": --paged tiles are made by this program when the pager asks; export without --paged";
        return false;
    }
    if (!osgReliefExamples::checkSceneOutput(file, error)) return false;
    // The counters are nested cull callbacks on the shared meshes and imposters: lifted off for
    // the write (OSG has no serializer for them), put back after.
    std::vector<std::pair<osg::Node*, osg::ref_ptr<osg::Callback>>> lifted;
    auto lift = [&](osg::Node* n) {
        if (n && n->getCullCallback())
        {
            lifted.emplace_back(n, n->getCullCallback());
            n->setCullCallback(nullptr);
        }
    };
    for (auto& m : shown.meshes) lift(m.get());
    for (auto& i : shown.imposters) lift(i.get());
    for (Archetype& a : shown.city.archetypes) lift(a.mesh.get());
    std::cerr << "osgreliefcity: exporting to " << file << "\n";
    const std::uintmax_t bytes = osgReliefExamples::writeSceneAtomically(*shown.content, file, error);
    for (auto& l : lifted) l.first->setCullCallback(l.second.get());
    if (bytes == 0) return false;
    std::cout << "exported " << shown.summary << " to " << file << " (" << bytes << " bytes)\n";
    return true;
}

// --write-path: the poses as an osg::AnimationPath, one control point a second.
bool writePath(const std::vector<CameraPose>& path, const std::string& file, std::string& error)
{
    osg::ref_ptr<osg::AnimationPath> ap = new osg::AnimationPath;
    for (std::size_t k = 0; k < path.size(); ++k)
    {
        const osg::Matrixd cameraToWorld = osg::Matrixd::inverse(osg::Matrixd::lookAt(path[k].eye, path[k].centre, path[k].up));
        ap->insert(double(k), osg::AnimationPath::ControlPoint(path[k].eye, cameraToWorld.getRotate()));
    }
    std::ostringstream text;
    text.precision(17);
    ap->write(text);
    if (!osgReliefExamples::writeAtomically("osgreliefcity", file, text.str()))
    {
        error = file + ": the path could not be written";
        return false;
    }
    return true;
}

}

int main(int argc, char** argv)
{
    Settings s;
    std::string error;
    if (!parse(argc, argv, s, error)) return fail(error, 2);
    if (!s.picturesDir.empty()) // before any bake
    {
        std::error_code ec;
        std::filesystem::create_directories(s.picturesDir, ec);
        if (ec) return fail("--pictures " + s.picturesDir + ": cannot create the directory: " + ec.message());
    }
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
    if (!s.exportFile.empty() && !osgReliefExamples::checkSceneOutput(s.exportFile, error)) return fail(error, 2);
    Shown shown;
    if (!(s.sceneFile.empty() ? loadCity(s, shown, error) : loadScene(s, shown, error))) return fail(error);
    applyImposterSettings(shown, s);
    if (!s.exportFile.empty() && !exportScene(shown, s.exportFile, error)) return fail(error);
    const std::vector<CameraPose> path = loadPath(s, shown, error);
    if (path.empty()) return fail(error);
    if (!s.writePathFile.empty() && !writePath(path, s.writePathFile, error)) return fail(error);
    osg::ref_ptr<osg::Group> scene = withSun(shown.content.get());
    if (s.bench) return runBench(shown, scene.get(), s, ctx.get());
    if (s.memoryCycles > 0 && s.headless) return runMemoryCycles(shown, scene.get(), s, ctx.get());
    if (s.views > 1 && s.headless) return runViews(shown, scene.get(), s, ctx.get());
    if (s.headless) return runHeadless(shown, scene.get(), s, ctx.get());
    return runInteractive(shown, scene.get(), s);
}
