// osgreliefbench: cost and accuracy of the relief intersection methods.
//
//   osgreliefbench --cpu [--csv FILE] [--precompute-csv FILE] [--markdown FILE] [--quick]
//                  [--stride N] [--threads N] [--check]
//
// --cpu runs the CPU reference of every method over the reference heightfields (scenes/),
// against `analytic`, and prints Markdown tables; the CSV files hold every figure.
#include "../common/CommandLine.h"
#include "../common/GpuTimer.h"
#include "../common/ReportIO.h"
#include "../common/WritePng.h"
#include "FidelityBench.h"
#include "Report.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/Heightfield>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>

#include <osg/GLExtensions>
#include <osgViewer/Viewer>
#include <osgRelief/Intersection>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/SafetyRadius>
#include <osgRelief/Version>

#include "ReferenceHeightfields.h"

#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Material>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace osgRelief;
using Clock = std::chrono::steady_clock;

namespace {

struct Options
{
    bool cpu = false, quick = false, check = false, bake = false, gpu = false, report = false, layouts = false, fidelity = false;
    FidelityBenchOptions fid;
    TownSceneOptions town;
    std::string plot;
    std::string csv, precomputeCsv, markdown, radiusPng, picture;
    int stride = 4;
    int threads = 0;
    std::vector<int> resolutions, angles;
};

bool parseList(const char* s, std::vector<int>& out, int lo, int hi)
{
    out.clear();
    std::stringstream in(s);
    for (std::string item; std::getline(in, item, ',');)
    {
        char* end = nullptr;
        const long v = std::strtol(item.c_str(), &end, 10);
        if (item.empty() || *end || v < lo || v > hi) return false;
        out.push_back(int(v));
    }
    return !out.empty();
}

std::string machineDescription() { return osgReliefExamples::machineDescription(); }

// One variant of a method as the report names it.
struct Variant
{
    std::string name; // CSV `method`
    Method method;
    double epsilon = 0.0;
    ZeroRadius zero = ZeroRadius::StepExact;
    bool hugeToo = false; // also run at the largest resolution
};

struct Row
{
    std::string heightfield;
    int resolution;
    int angle;
    std::string method;
    double epsilon;
    int rays;
    double fetchesMean, fetchesP99, missRate, falseHitRate, depthRmse, nsPerRay;
    double depthMax, iterationsMean;
    int exhausted;
};

struct PrecomputeRow
{
    int resolution;
    double epsilon, seconds;
    int threads;
    std::string heightfield;
    double meanRadius;
};

// The 800x600 view of the unit box: eye at `angle` degrees from the vertical, azimuth 30 degrees,
// distance 3, vertical field of view 34 degrees so the bounding sphere fills the height.
std::vector<Ray> cameraRays(int angleDeg, int stride)
{
    const double theta = glm::radians(double(angleDeg)), phi = glm::radians(30.0);
    const glm::dvec3 centre(0.5);
    const glm::dvec3 eye = centre + 3.0 * glm::dvec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
    const glm::dvec3 up = angleDeg < 1 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
    const glm::dmat4 vp = glm::perspective(glm::radians(34.0), 800.0 / 600.0, 0.1, 10.0) * glm::lookAt(eye, centre, up);
    const glm::dmat4 inv = glm::inverse(vp);
    std::vector<Ray> rays;
    for (int py = stride / 2; py < 600; py += stride)
        for (int px = stride / 2; px < 800; px += stride)
        {
            const glm::dvec4 ndc((px + 0.5) / 400.0 - 1.0, (py + 0.5) / 300.0 - 1.0, 1.0, 1.0);
            const glm::dvec4 far = inv * ndc;
            const Ray r{eye, glm::normalize(glm::dvec3(far) / far.w - eye)};
            double t0, t1;
            if (clipToUnitBox(r, t0, t1)) rays.push_back(r);
        }
    return rays;
}

struct Prepared
{
    const Heightfield* field;
    const MinMaxPyramid* pyramid;
    std::map<double, SafetyRadius>* radii;
};

Hit cast(const Variant& v, const Prepared& p, const Ray& r)
{
    switch (v.method)
    {
    case Method::Binary: return intersectBinary(*p.field, r);
    case Method::Exact: return intersectExact(*p.field, r);
    case Method::Analytic: return intersectAnalytic(*p.field, r);
    case Method::MaxMip: return intersectMaxMip(*p.field, *p.pyramid, r);
    case Method::Robust: {
        RobustParams params;
        params.zeroRadius = v.zero;
        return intersectRobust(*p.field, p.radii->at(v.epsilon), r, params);
    }
    }
    return Hit();
}

Row measure(const Variant& v, const Prepared& p, const std::vector<Ray>& rays, const std::vector<Hit>& reference)
{
    Row row{};
    row.method = v.name;
    row.epsilon = v.method == Method::Robust ? v.epsilon : 0.0;
    row.rays = int(rays.size());
    std::vector<Hit> hits(rays.size());
    const auto start = Clock::now();
    for (std::size_t k = 0; k < rays.size(); ++k) hits[k] = cast(v, p, rays[k]);
    const double ns = std::chrono::duration<double, std::nano>(Clock::now() - start).count();
    row.nsPerRay = rays.empty() ? 0.0 : ns / rays.size();

    const double n = p.field->width();
    std::vector<int> fetches;
    fetches.reserve(rays.size());
    double sumFetches = 0, sumIterations = 0, sumSq = 0, maxErr = 0;
    int refHits = 0, refMisses = 0, misses = 0, falseHits = 0, both = 0;
    for (std::size_t k = 0; k < rays.size(); ++k)
    {
        const Hit& h = hits[k];
        fetches.push_back(h.fetches);
        sumFetches += h.fetches;
        sumIterations += h.iterations;
        row.exhausted += h.exhausted ? 1 : 0;
        if (reference[k].hit)
        {
            ++refHits;
            if (!h.hit) ++misses;
        }
        else
        {
            ++refMisses;
            if (h.hit) ++falseHits;
        }
        if (h.hit && reference[k].hit)
        {
            // The unit box is the view volume: normalized = world, a texel is 1/N.
            const double e = glm::length(h.uvw - reference[k].uvw) * n;
            sumSq += e * e;
            maxErr = std::max(maxErr, e);
            ++both;
        }
    }
    std::sort(fetches.begin(), fetches.end());
    row.fetchesMean = rays.empty() ? 0.0 : sumFetches / rays.size();
    row.fetchesP99 = fetches.empty() ? 0.0 : fetches[std::min(fetches.size() - 1, std::size_t(0.99 * fetches.size()))];
    row.iterationsMean = rays.empty() ? 0.0 : sumIterations / rays.size();
    row.missRate = refHits ? double(misses) / refHits : 0.0;
    row.falseHitRate = refMisses ? double(falseHits) / refMisses : 0.0;
    row.depthRmse = both ? std::sqrt(sumSq / both) : 0.0;
    row.depthMax = maxErr;
    return row;
}

std::string fmt(double v, int precision = 3)
{
    std::ostringstream s;
    s << std::setprecision(precision) << v;
    return s.str();
}

bool writeAtomically(const std::string& path, const std::string& text)
{
    return osgReliefExamples::writeAtomically("osgreliefbench", path, text);
}

const Row* find(const std::vector<Row>& rows, const std::string& hf, int res, int angle, const std::string& method, double eps)
{
    for (const Row& r : rows)
        if (r.heightfield == hf && r.resolution == res && r.angle == angle && r.method == method && std::fabs(r.epsilon - eps) < 1e-12)
            return &r;
    return nullptr;
}

std::string variantLabel(const Variant& v)
{
    if (v.method != Method::Robust) return v.name;
    return v.name + " e=" + fmt(v.epsilon);
}

bool writePng(const std::string& path, int width, int height, int channels, const std::vector<unsigned char>& pixels)
{
    return osgReliefExamples::writePng("osgreliefbench", path, width, height, channels, pixels);
}

// Grey-level montage: per heightfield, its heights, then its radii at three epsilons (white =
// 32 texels or more), like the paper's Fig. 12. Written through osgDB, atomically.
int writeRadiusPicture(const std::string& path, int threads)
{
    const int n = 256, cols = 4;
    const std::vector<double> eps = {0.0, 0.02, 0.1};
    const std::vector<std::string>& names = osgReliefScenes::referenceNames();
    const int W = cols * n + (cols - 1) * 4, H = int(names.size()) * n + (int(names.size()) - 1) * 4;
    std::vector<unsigned char> pixels(std::size_t(W) * H, 255);
    for (std::size_t row = 0; row < names.size(); ++row)
    {
        const Heightfield f = osgReliefScenes::reference(names[row], n);
        auto put = [&](int col, auto value) {
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i)
                {
                    // Image rows go down; v goes up.
                    const int x = col * (n + 4) + i, y = int(row) * (n + 4) + (n - 1 - j);
                    pixels[std::size_t(y) * W + x] = (unsigned char)std::lround(255.0 * std::clamp(value(i, j), 0.0, 1.0));
                }
        };
        put(0, [&](int i, int j) { return double(f.at(i, j)); });
        for (std::size_t e = 0; e < eps.size(); ++e)
        {
            SafetyRadiusParams sp;
            sp.epsilon = eps[e];
            sp.threads = threads;
            const SafetyRadius r = SafetyRadius::compute(f, sp);
            put(int(e) + 1, [&](int i, int j) { return r.at(i, j) / 32.0; });
        }
        std::cerr << "radius picture: " << names[row] << " done\n";
    }
    if (!writePng(path, W, H, 1, pixels)) return 1;
    std::cerr << "radius picture: " << path << " (" << W << "x" << H << ")\n";
    return 0;
}

// A geode of one lit geometry with per-vertex normals and a diffuse colour (none: OSG's default).
osg::ref_ptr<osg::Node> meshNode(osg::Vec3Array* v, osg::Vec3Array* n, osg::PrimitiveSet* primitives, const osg::Vec4* diffuse)
{
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setVertexArray(v);
    g->setNormalArray(n, osg::Array::BIND_PER_VERTEX);
    g->addPrimitiveSet(primitives);
    g->setUseDisplayList(false);
    g->setUseVertexBufferObjects(true);
    if (diffuse)
    {
        osg::ref_ptr<osg::Material> m = new osg::Material;
        m->setDiffuse(osg::Material::FRONT_AND_BACK, *diffuse);
        g->getOrCreateStateSet()->setAttribute(m.get());
    }
    osg::ref_ptr<osg::Geode> geode = new osg::Geode;
    geode->addDrawable(g.get());
    return geode;
}

// A bumpy sphere of slices x stacks x 2 triangles, for the bake benchmark.
osg::ref_ptr<osg::Node> bumpySphere(int slices, int stacks)
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
    osg::ref_ptr<osg::Vec3Array> n = new osg::Vec3Array;
    for (int j = 0; j <= stacks; ++j)
        for (int i = 0; i <= slices; ++i)
        {
            const double th = M_PI * j / stacks, ph = 2 * M_PI * i / slices;
            const osg::Vec3 d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
            const float r = 1.0f + 0.08f * float(std::sin(9 * ph) * std::sin(7 * th));
            v->push_back(d * r);
            n->push_back(d);
        }
    osg::ref_ptr<osg::DrawElementsUInt> tris = new osg::DrawElementsUInt(GL_TRIANGLES);
    for (int j = 0; j < stacks; ++j)
        for (int i = 0; i < slices; ++i)
        {
            const unsigned a = j * (slices + 1) + i, b = a + 1, c = a + slices + 1, d = c + 1;
            for (unsigned k : {a, c, d, a, d, b}) tris->push_back(k);
        }
    const osg::Vec4 color(0.7f, 0.6f, 0.5f, 1.0f);
    return meshNode(v.get(), n.get(), tris.get(), &color);
}

// Boxes as one triangle mesh (a stepped tower with a cantilevered balcony: not a heightfield).
osg::ref_ptr<osg::Node> tower()
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
    osg::ref_ptr<osg::Vec3Array> n = new osg::Vec3Array;
    auto quad = [&](osg::Vec3 a, osg::Vec3 b, osg::Vec3 c, osg::Vec3 d) {
        osg::Vec3 nn = (b - a) ^ (c - a);
        nn.normalize();
        for (const osg::Vec3& p : {a, b, c, a, c, d})
        {
            v->push_back(p);
            n->push_back(nn);
        }
    };
    auto box = [&](osg::Vec3 lo, osg::Vec3 hi) {
        const osg::Vec3 p[8] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), lo.z()}, {lo.x(), hi.y(), lo.z()},
                                {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()}, {hi.x(), hi.y(), hi.z()}, {lo.x(), hi.y(), hi.z()}};
        quad(p[0], p[3], p[2], p[1]);
        quad(p[4], p[5], p[6], p[7]);
        quad(p[0], p[1], p[5], p[4]);
        quad(p[1], p[2], p[6], p[5]);
        quad(p[2], p[3], p[7], p[6]);
        quad(p[3], p[0], p[4], p[7]);
    };
    box({-1, -1, 0}, {1, 1, 1.2f});
    box({-0.7f, -0.7f, 1.2f}, {0.7f, 0.7f, 2.2f});
    box({-0.4f, -0.4f, 2.2f}, {0.4f, 0.4f, 2.8f});
    box({1.0f, -0.5f, 0.7f}, {1.6f, 0.5f, 0.8f}); // balcony, open underneath
    for (int k = 0; k < 4; ++k) box({-1.1f, -0.8f + 0.45f * k, 0.3f}, {-1.0f, -0.55f + 0.45f * k, 0.9f}); // window frames
    const osg::Vec4 color(0.85f, 0.75f, 0.6f, 1.0f);
    return meshNode(v.get(), n.get(), new osg::DrawArrays(GL_TRIANGLES, 0, GLsizei(v->size())), &color);
}

int writePicture(const std::string& path)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    if (!ctx)
    {
        std::cerr << "osgreliefbench: " << error << "\n";
        return 1;
    }
    const int w = 320, h = 240;
    std::vector<osg::ref_ptr<osg::Node>> meshes = {bumpySphere(120, 80), tower()};
    std::vector<unsigned char> pixels(std::size_t(2 * w) * h * meshes.size() * 4, 255);
    osgViewer::Viewer viewer;
    ctx->setUpViewer(viewer, w, h);
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(w, h, 1, GL_RGBA, GL_UNSIGNED_BYTE);
    osg::Camera* cam = viewer.getCamera();
    cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
    cam->attach(osg::Camera::COLOR_BUFFER, image.get());
    cam->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
    cam->setClearColor(osg::Vec4(0.82f, 0.86f, 0.9f, 1.0f));
    osg::ref_ptr<osg::Group> root = new osg::Group;
    viewer.setSceneData(root.get());
    viewer.realize();
    for (std::size_t row = 0; row < meshes.size(); ++row)
    {
        ReliefBaker baker(ctx.get());
        BakeOptions o;
        o.depthResolution = 256;
        o.colorResolution = 256;
        ReliefAsset asset;
        BakeReport report;
        if (!baker.bake(meshes[row].get(), o, asset, report, error))
        {
            std::cerr << "osgreliefbench: " << error << "\n";
            return 1;
        }
        osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
        if (!imposter->setAsset(asset, error))
        {
            std::cerr << "osgreliefbench: " << error << "\n";
            return 1;
        }
        const osg::BoundingSphere bs = meshes[row]->getBound();
        const osg::Vec3d eye = bs.center() + osg::Vec3d(2.2, -2.6, 1.9) * (bs.radius() * 0.95);
        cam->setViewMatrix(osg::Matrixd::lookAt(eye, osg::Vec3d(bs.center()), osg::Vec3d(0, 0, 1)));
        cam->setProjectionMatrixAsPerspective(30.0, double(w) / h, 0.1 * bs.radius(), 20.0 * bs.radius());
        for (int col = 0; col < 2; ++col)
        {
            root->removeChildren(0, root->getNumChildren());
            root->addChild(col == 0 ? meshes[row].get() : static_cast<osg::Node*>(imposter.get()));
            viewer.frame();
            for (int y = 0; y < h; ++y)
                std::memcpy(&pixels[((std::size_t(row) * h + (h - 1 - y)) * 2 * w + std::size_t(col) * w) * 4], image->data(0, y),
                            std::size_t(w) * 4);
        }
        std::cerr << "picture: " << (row == 0 ? "bumpy sphere" : "tower") << ": " << asset.views.size() << " views\n";
        root->removeChildren(0, root->getNumChildren());
    }
    if (!writePng(path, 2 * w, int(h * meshes.size()), 4, pixels)) return 1;
    std::cerr << "picture: " << path << "\n";
    return 0;
}

using osgReliefExamples::GpuTimer;

// The heightfield as a triangle mesh over the unit box, 2 N^2 triangles, lit like a mesh.
osg::ref_ptr<osg::Node> heightfieldMesh(const Heightfield& f)
{
    const int W = f.width(), H = f.height();
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
    osg::ref_ptr<osg::Vec3Array> n = new osg::Vec3Array;
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i)
        {
            v->push_back(osg::Vec3((i + 0.5f) / W, (j + 0.5f) / H, f.at(i, j)));
            const float dx = (f.clampedAt(i + 1, j) - f.clampedAt(i - 1, j)) * 0.5f * W,
                        dy = (f.clampedAt(i, j + 1) - f.clampedAt(i, j - 1)) * 0.5f * H;
            osg::Vec3 nn(-dx, -dy, 1.0f);
            nn.normalize();
            n->push_back(nn);
        }
    osg::ref_ptr<osg::DrawElementsUInt> tris = new osg::DrawElementsUInt(GL_TRIANGLES);
    for (int j = 0; j + 1 < H; ++j)
        for (int i = 0; i + 1 < W; ++i)
        {
            const unsigned a = j * W + i, b = a + 1, c = a + W, d = c + 1;
            for (unsigned k : {a, b, d, a, d, c}) tris->push_back(k);
        }
    return meshNode(v.get(), n.get(), tris.get(), nullptr);
}

int runGpu(const Options& opt)
{
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    if (!ctx)
    {
        std::cerr << "osgreliefbench: " << error << "\n";
        return 1;
    }
    const int w = 800, h = 600, frames = opt.quick ? 2 : 5;
    osgViewer::Viewer viewer;
    ctx->setUpViewer(viewer, w, h);
    osg::ref_ptr<osg::Image> color = new osg::Image;
    color->allocateImage(w, h, 1, GL_RGBA, GL_FLOAT);
    color->setInternalTextureFormat(GL_RGBA32F_ARB);
    osg::Camera* cam = viewer.getCamera();
    cam->setRenderTargetImplementation(osg::Camera::FRAME_BUFFER_OBJECT);
    cam->attach(osg::Camera::COLOR_BUFFER, color.get());
    cam->attach(osg::Camera::DEPTH_BUFFER, GL_DEPTH_COMPONENT24);
    cam->setClearColor(osg::Vec4(0, 0, 0, 0));
    cam->setComputeNearFarMode(osg::CullSettings::DO_NOT_COMPUTE_NEAR_FAR);
    GpuTimer timer;
    cam->setInitialDrawCallback(new GpuTimer::Begin(&timer));
    cam->setFinalDrawCallback(new GpuTimer::End(&timer));
    // The CPU report's 45-degree view of the unit box.
    const double theta = osg::DegreesToRadians(45.0), phi = osg::DegreesToRadians(30.0);
    const osg::Vec3d centre(0.5, 0.5, 0.5);
    const osg::Vec3d eye = centre + osg::Vec3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)) * 3.0;
    cam->setViewMatrix(osg::Matrixd::lookAt(eye, centre, osg::Vec3d(0, 0, 1)));
    cam->setProjectionMatrixAsPerspective(34.0, double(w) / h, 0.1, 10.0);
    osg::ref_ptr<osg::Group> root = new osg::Group;
    viewer.setSceneData(root.get());
    viewer.realize();
    // Median GPU (timer query) and wall (viewer.frame(), read-back included) milliseconds.
    auto timeFrames = [&]() {
        std::vector<double> gpu, wall;
        viewer.frame(); // warm up: compile, upload
        for (int k = 0; k < frames; ++k)
        {
            const auto start = Clock::now();
            viewer.frame();
            wall.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
            gpu.push_back(timer.lastMs);
        }
        std::sort(gpu.begin(), gpu.end());
        std::sort(wall.begin(), wall.end());
        return std::pair<double, double>(gpu[gpu.size() / 2], wall[wall.size() / 2]);
    };
    const Method methods[] = {Method::Binary, Method::Exact, Method::Robust, Method::Analytic, Method::MaxMip};
    std::ostringstream md;
    md << "### GPU frame time\n\nMedian of " << frames << " frames, GL timer queries, 800x600, 45 degrees, the unit box filling the "
       << "view. Renderer: " << ctx->description()
       << " (on a CPU rasterizer only ratios within one run mean anything). Machine: " << machineDescription()
       << ". Each cell: GPU ms (timer query) / wall ms per frame (800x600 RGBA float read-back "
       << "included) / mean loop iterations per covered pixel; the mesh cell has no iterations.\n\n"
       << "| heightfield | res | mesh (2N^2 triangles) ms |";
    for (Method m : methods) md << " " << methodName(m) << " |";
    md << "\n|---|---|---|---|---|---|---|---|\n";
    const std::vector<int> resolutions = opt.quick ? std::vector<int>{64} : std::vector<int>{64, 256};
    for (const std::string& name : osgReliefScenes::referenceNames())
        for (int res : resolutions)
        {
            const Heightfield field = osgReliefScenes::reference(name, res);
            ReliefAsset asset;
            asset.boundsMax = glm::dvec3(1.0);
            asset.methods = {Method::Robust, Method::MaxMip};
            ReliefView v;
            v.worldToNormalized = ReliefProjection::box(glm::dvec3(0.0), glm::dvec3(1.0)).worldToNormalized();
            v.heights = field;
            v.radius = SafetyRadius::compute(field).data();
            asset.views.push_back(v);
            osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
            if (!imposter->setAsset(asset, error))
            {
                std::cerr << "osgreliefbench: " << error << "\n";
                return 1;
            }
            imposter->setExactDepth(true);
            root->removeChildren(0, root->getNumChildren());
            root->addChild(heightfieldMesh(field).get());
            const auto meshMs = timeFrames();
            md << "| " << name << " | " << res << " | " << fmt(meshMs.first) << " / " << fmt(meshMs.second) << " |";
            root->removeChildren(0, root->getNumChildren());
            root->addChild(imposter.get());
            for (Method m : methods)
            {
                imposter->setMethod(m);
                imposter->setOutputIterations(false);
                const auto ms = timeFrames();
                imposter->setOutputIterations(true);
                viewer.frame();
                double sum = 0;
                int covered = 0;
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x)
                    {
                        const float* p = reinterpret_cast<const float*>(color->data(x, y));
                        if (p[3] > 0.5f)
                        {
                            sum += p[0];
                            ++covered;
                        }
                    }
                md << " " << fmt(ms.first) << " / " << fmt(ms.second) << " / " << fmt(covered ? sum / covered : 0.0) << " |";
                std::cerr << "gpu: " << name << " " << res << " " << methodName(m) << " " << fmt(ms.second) << " ms wall\n";
            }
            md << "\n";
        }
    std::cout << md.str();
    if (!opt.markdown.empty() && !writeAtomically(opt.markdown, md.str())) return 1;
    if (timer.lastMs < 0)
    {
        std::cerr << "osgreliefbench: this context has no timer queries (GL_ARB_timer_query)\n";
        return 1;
    }
    return 0;
}

int runBake(const Options& opt)
{
    const int slices = 250, stacks = 200;
    osg::ref_ptr<osg::Node> mesh = bumpySphere(slices, stacks);
    std::string error;
    osg::ref_ptr<HeadlessContext> ctx = HeadlessContext::create(error);
    if (!ctx)
    {
        std::cerr << "osgreliefbench: " << error << "\n";
        return 1;
    }
    ReliefBaker baker(ctx.get());
    BakeOptions o;
    o.layout = BakeLayout::Cube6;
    o.depthResolution = 256;
    o.colorResolution = 512;
    o.methods = {Method::Robust, Method::MaxMip};
    o.threads = opt.threads;
    ReliefAsset asset;
    BakeReport report;
    // Twice: the first run pays for shader compilation and driver start-up.
    for (int run = 0; run < 2; ++run)
        if (!baker.bake(mesh.get(), o, asset, report, error))
        {
            std::cerr << "osgreliefbench: " << error << "\n";
            return 1;
        }
    std::cout << "### Bake benchmark\n\n"
              << 2 * slices * stacks << " triangles, cube6, 256^2 depth, 512^2 colour, robust (e=0) and maxmip; "
              << "second of two runs. Machine: " << machineDescription() << ". Renderer: " << ctx->description() << ".\n\n"
              << "| GPU render (s) | CPU precompute (s) | measuring (s) | views | asset bytes |\n|---|---|---|---|---|\n| "
              << fmt(report.gpuSeconds) << " | " << fmt(report.cpuSeconds) << " | " << fmt(report.measureSeconds) << " | "
              << report.views.size() << " | " << encodeReliefAsset(asset).size() << " |\n\n";
    std::cout << report.text();
    return 0;
}

// What --cpu measures: the sizes, angles and rays, and the method variants.
struct CpuPlan
{
    std::vector<int> resolutions, angles;
    int hugeResolution = 4096, stride = 4, threads = 1;
    double looseEps = 0.02;
    std::vector<Variant> variants;
    std::vector<std::vector<Ray>> raysByAngle;
};

// What it measured.
struct CpuResults
{
    std::vector<Row> rows;
    std::vector<PrecomputeRow> precompute;
    double totalSeconds = 0.0;
};

CpuPlan planCpu(const Options& opt)
{
    CpuPlan plan;
    plan.resolutions = opt.quick ? std::vector<int>{32, 64} : std::vector<int>{32, 64, 128, 256, 512, 1024, 4096};
    if (!opt.resolutions.empty()) plan.resolutions = opt.resolutions;
    plan.angles = opt.quick ? std::vector<int>{45} : std::vector<int>{0, 45, 80};
    if (!opt.angles.empty()) plan.angles = opt.angles;
    plan.stride = opt.quick ? 16 : opt.stride;
    plan.threads = std::max(1, opt.threads > 0 ? opt.threads : int(std::thread::hardware_concurrency()));
    const double looseEps = plan.looseEps;

    plan.variants = {
        {"binary", Method::Binary},
        {"exact", Method::Exact},
        {"robust", Method::Robust, 0.0, ZeroRadius::StepExact, true},
        {"robust", Method::Robust, looseEps, ZeroRadius::StepExact, false},
        {"robust_clamp", Method::Robust, looseEps, ZeroRadius::ClampToOne, false},
        {"maxmip", Method::MaxMip, 0.0, ZeroRadius::StepExact, true},
        {"analytic", Method::Analytic, 0.0, ZeroRadius::StepExact, true},
    };

    for (int a : plan.angles) plan.raysByAngle.push_back(cameraRays(a, plan.stride));

    return plan;
}

// Every heightfield at every size: the safety radius precompute, then each variant's rays.
CpuResults measureCpu(const CpuPlan& plan)
{
    const std::vector<int>& resolutions = plan.resolutions;
    const std::vector<int>& angles = plan.angles;
    const int hugeResolution = plan.hugeResolution, threads = plan.threads;
    const double looseEps = plan.looseEps;
    const std::vector<Variant>& variants = plan.variants;
    const std::vector<std::vector<Ray>>& raysByAngle = plan.raysByAngle;
    CpuResults out;
    std::vector<Row>& rows = out.rows;
    std::vector<PrecomputeRow>& precompute = out.precompute;
    const auto runStart = Clock::now();
    int step = 0;
    const int steps = int(osgReliefScenes::referenceNames().size() * resolutions.size());
    for (const std::string& name : osgReliefScenes::referenceNames())
        for (int res : resolutions)
        {
            ++step;
            const bool huge = res >= hugeResolution;
            std::cerr << "[" << step << "/" << steps << "] " << name << " " << res << "x" << res << ": " << std::flush;
            const Heightfield field = osgReliefScenes::reference(name, res);
            const MinMaxPyramid pyramid(field);
            std::map<double, SafetyRadius> radii;
            for (double eps : {0.0, looseEps})
            {
                if (huge && eps != 0.0) continue; // the largest size: the exact variant only
                SafetyRadiusParams sp;
                sp.epsilon = eps;
                sp.threads = threads;
                const auto t0 = Clock::now();
                SafetyRadius r = SafetyRadius::compute(field, sp);
                const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
                double sum = 0;
                for (std::uint8_t v : r.data()) sum += v;
                precompute.push_back({res, eps, seconds, threads, name, sum / r.data().size()});
                std::cerr << "radius(e=" << eps << ") " << fmt(seconds) << " s, " << std::flush;
                radii.emplace(eps, std::move(r));
            }
            const Prepared prepared{&field, &pyramid, &radii};
            for (std::size_t ai = 0; ai < angles.size(); ++ai)
            {
                const std::vector<Ray>& rays = raysByAngle[ai];
                std::vector<Hit> reference(rays.size());
                for (std::size_t k = 0; k < rays.size(); ++k) reference[k] = intersectAnalytic(field, rays[k]);
                for (const Variant& v : variants)
                {
                    if (huge && !v.hugeToo) continue;
                    Row row = measure(v, prepared, rays, reference);
                    row.heightfield = name;
                    row.resolution = res;
                    row.angle = angles[ai];
                    rows.push_back(row);
                }
                std::cerr << angles[ai] << "deg " << std::flush;
            }
            std::cerr << "(" << fmt(std::chrono::duration<double>(Clock::now() - runStart).count()) << " s so far)\n";
        }
    out.totalSeconds = std::chrono::duration<double>(Clock::now() - runStart).count();

    return out;
}

// The CSV files: the required columns first, in the required order; extra columns after them.
bool writeCpuCsv(const Options& opt, const CpuResults& res)
{
    const std::vector<Row>& rows = res.rows;
    const std::vector<PrecomputeRow>& precompute = res.precompute;
    std::ostringstream csv;
    csv << "heightfield,resolution,angle_deg,method,epsilon,rays,fetches_mean,fetches_p99,miss_rate,false_hit_rate,"
           "depth_rmse_texels,ns_per_ray,depth_max_texels,iterations_mean,exhausted\n";
    for (const Row& r : rows)
        csv << r.heightfield << "," << r.resolution << "," << r.angle << "," << r.method << "," << r.epsilon << "," << r.rays << ","
            << fmt(r.fetchesMean, 6) << "," << r.fetchesP99 << "," << fmt(r.missRate, 6) << "," << fmt(r.falseHitRate, 6) << ","
            << fmt(r.depthRmse, 6) << "," << fmt(r.nsPerRay, 6) << "," << fmt(r.depthMax, 6) << "," << fmt(r.iterationsMean, 6) << ","
            << r.exhausted << "\n";
    std::ostringstream pcsv;
    pcsv << "resolution,epsilon,seconds,threads,heightfield,mean_radius\n";
    for (const PrecomputeRow& p : precompute)
        pcsv << p.resolution << "," << p.epsilon << "," << fmt(p.seconds, 6) << "," << p.threads << "," << p.heightfield << ","
             << fmt(p.meanRadius, 6) << "\n";
    if (!opt.csv.empty() && !writeAtomically(opt.csv, csv.str())) return false;
    if (!opt.precomputeCsv.empty() && !writeAtomically(opt.precomputeCsv, pcsv.str())) return false;

    return true;
}

// The Markdown report: mean fetches, the targets, the precompute.
std::string cpuMarkdown(const Options& opt, const CpuPlan& plan, const CpuResults& res)
{
    const std::vector<int>& resolutions = plan.resolutions;
    const std::vector<int>& angles = plan.angles;
    const int stride = plan.stride, threads = plan.threads;
    const double looseEps = plan.looseEps;
    const std::vector<Variant>& variants = plan.variants;
    const std::vector<std::vector<Ray>>& raysByAngle = plan.raysByAngle;
    const std::vector<Row>& rows = res.rows;
    const std::vector<PrecomputeRow>& precompute = res.precompute;
    const double totalSeconds = res.totalSeconds;
    std::ostringstream md;
    const std::time_t now = std::time(nullptr);
    char date[32];
    std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
    md << "### CPU reference, " << (opt.quick ? "quick run" : "full run") << " (osgRelief " << osgReliefGetVersion() << ", " << date
       << ")\n\n"
       << "Machine: " << machineDescription() << ". Renderer: none (CPU reference of each method, "
       << "one thread; the precompute on " << threads << "). View: 800x600, one ray per " << stride << "x" << stride
       << " pixels that see the unit box (";
    for (std::size_t a = 0; a < angles.size(); ++a) md << (a ? ", " : "") << raysByAngle[a].size() << " rays at " << angles[a] << " deg";
    md << "), azimuth 30 deg. Whole run: " << fmt(totalSeconds) << " s.\n\n";
    const int mainAngle = 45;
    md << "Mean fetches per ray at " << mainAngle << " deg (miss rate against analytic in brackets where not 0):\n\n";
    md << "| heightfield | res |";
    for (const Variant& v : variants) md << " " << variantLabel(v) << " |";
    md << "\n|---|---|";
    for (std::size_t k = 0; k < variants.size(); ++k) md << "---|";
    md << "\n";
    for (const std::string& name : osgReliefScenes::referenceNames())
        for (int res : resolutions)
        {
            md << "| " << name << " | " << res << " |";
            for (const Variant& v : variants)
            {
                const Row* r = find(rows, name, res, mainAngle, v.name, v.method == Method::Robust ? v.epsilon : 0.0);
                if (!r)
                {
                    md << " - |";
                    continue;
                }
                md << " " << fmt(r->fetchesMean, 3);
                if (r->missRate > 0) md << " (" << fmt(100.0 * r->missRate, 2) << "%)";
                md << " |";
            }
            md << "\n";
        }

    // Targets of the foundation issue, computed from the rows above.
    md << "\nTargets:\n\n";
    const int big = opt.quick ? 64 : 1024, small = opt.quick ? 32 : 64;
    for (const std::string& name : osgReliefScenes::referenceNames())
    {
        const Row* bin = find(rows, name, big, mainAngle, "binary", 0.0);
        if (!bin) continue;
        for (const Variant& v : variants)
        {
            if (v.method != Method::Robust) continue;
            const Row* r = find(rows, name, big, mainAngle, v.name, v.epsilon);
            const Row* r0 = find(rows, name, small, mainAngle, v.name, v.epsilon);
            if (!r || !r0) continue;
            const double ratio = r->fetchesMean / bin->fetchesMean, flat = r->fetchesMean / r0->fetchesMean;
            md << "- " << name << ", " << variantLabel(v) << ": " << fmt(ratio, 3) << "x binary's fetches at " << big
               << "^2 (target <= 1.3: " << (ratio <= 1.3 ? "met" : "not met") << "); " << big << "^2 / " << small << "^2 = " << fmt(flat, 3)
               << " (target <= 1.3: " << (flat <= 1.3 ? "met" : "not met") << ")\n";
        }
        for (const char* exactName : {"maxmip", "robust"})
        {
            const Row* r = find(rows, name, big, mainAngle, exactName, 0.0);
            if (!r) continue;
            const double ratio = r->fetchesMean / bin->fetchesMean;
            md << "- " << name << ", exact method " << exactName
               << (std::strcmp(exactName, "robust") == 0 ? " e=0 (exact zero-radius steps)" : "") << ": miss rate " << fmt(r->missRate, 3)
               << ", " << fmt(ratio, 3) << "x binary's fetches at " << big
               << "^2 (target miss 0 and <= 2x: " << (r->missRate == 0 && ratio <= 2.0 ? "met" : "not met") << ")\n";
        }
    }
    for (int res : {256, 1024})
        for (const PrecomputeRow& p : precompute)
            if (p.resolution == res && p.epsilon == 0.0)
            {
                const double limit = res == 256 ? 2.0 : 30.0;
                md << "- safety radius " << p.heightfield << " " << res << "^2, e=0: " << fmt(p.seconds, 3) << " s on " << p.threads
                   << " threads (target < " << limit << " s: " << (p.seconds < limit ? "met" : "not met") << ")\n";
            }
    // The loose epsilon at 1024^2: at most 10 s on 2 cores (the cost issue's target).
    for (const PrecomputeRow& p : precompute)
        if (p.resolution == 1024 && p.epsilon == looseEps && looseEps > 0.0)
            md << "- safety radius " << p.heightfield << " 1024^2, e=" << looseEps << ": " << fmt(p.seconds, 3) << " s on " << p.threads
               << " threads (target <= 10 s on 2: " << (p.seconds <= 10.0 ? "met" : "not met") << ")\n";

    md << "\nSafety-radius precompute (seconds, " << threads << " threads):\n\n| heightfield | res | e=0 | e=" << looseEps
       << " | mean radius e=0 | mean radius e=" << looseEps << " |\n|---|---|---|---|---|---|\n";
    for (const std::string& name : osgReliefScenes::referenceNames())
        for (int res : resolutions)
        {
            const PrecomputeRow *a = nullptr, *b = nullptr;
            for (const PrecomputeRow& p : precompute)
                if (p.heightfield == name && p.resolution == res) (p.epsilon == 0.0 ? a : b) = &p;
            if (a)
                md << "| " << name << " | " << res << " | " << fmt(a->seconds) << " | " << (b ? fmt(b->seconds) : "-") << " | "
                   << fmt(a->meanRadius) << " | " << (b ? fmt(b->meanRadius) : "-") << " |\n";
        }
    return md.str();
}

// --check: every figure finite and in range, the exact methods exact.
int checkCpuRows(const std::vector<Row>& rows)
{
    int bad = 0;
    for (const Row& r : rows)
    {
        const double figures[] = {r.fetchesMean, r.fetchesP99, r.missRate, r.falseHitRate,
                                  r.depthRmse,   r.nsPerRay,   r.depthMax, r.iterationsMean};
        bool ok = r.rays > 0 && r.exhausted == 0;
        for (double f : figures) ok = ok && std::isfinite(f) && f >= 0.0;
        ok = ok && r.missRate <= 1.0 && r.falseHitRate <= 1.0;
        // The exact methods must be exact.
        if ((r.method == "maxmip" || r.method == "analytic" || (r.method == "robust" && r.epsilon == 0.0)) && r.missRate > 0.0) ok = false;
        if (!ok)
        {
            ++bad;
            std::cerr << "osgreliefbench: --check: bad row " << r.heightfield << " " << r.resolution << " " << r.angle << " " << r.method
                      << " e=" << r.epsilon << "\n";
        }
    }
    if (rows.empty())
    {
        std::cerr << "osgreliefbench: --check: no rows\n";
        return 1;
    }
    if (bad) return 1;
    std::cerr << "osgreliefbench: --check: " << rows.size() << " rows, all figures finite and in range\n";
    return 0;
}

int runCpu(const Options& opt)
{
    const CpuPlan plan = planCpu(opt);
    const CpuResults res = measureCpu(plan);
    if (!writeCpuCsv(opt, res)) return 1;
    const std::string md = cpuMarkdown(opt, plan, res);
    std::cout << md << std::flush;
    if (!opt.markdown.empty() && !writeAtomically(opt.markdown, md)) return 1;
    return opt.check ? checkCpuRows(res.rows) : 0;
}

}

// The options, read by osg::ArgumentParser and listed by osg::ApplicationUsage (CommandLine.h).
void declareOptions(osgReliefExamples::CommandLine& cl, Options& opt)
{
    using osgReliefExamples::CommandLine;
    auto text = [](std::string& out) { return [&out](const std::string& v) { out = v; }; };
    auto integer = [](const char* name, int lo, int hi, int& out) {
        return [=, &out](const std::string& v) { out = CommandLine::integer(name, v, lo, hi); };
    };
    auto list = [](const char* name, int lo, int hi, std::vector<int>& out) {
        return [=, &out](const std::string& v) {
            if (!parseList(v.c_str(), out, lo, hi))
                throw std::runtime_error(std::string(name) + " expects a comma-separated list of integers in [" + std::to_string(lo) +
                                         ", " + std::to_string(hi) + "], got '" + v + "'");
        };
    };
    // Reports
    cl.flag("--cpu", "CPU reference of every method against analytic (no GL)", [&] { opt.cpu = true; });
    cl.flag(
        "--gpu",
        "GPU time per frame (timer queries) and iterations per covered pixel of each method's shader, 800x600, 45 degrees, beside the mesh",
        [&] { opt.gpu = true; });
    cl.flag("--report",
            "every method's shader against the mesh: terrain, grid, car, statue, building at 32^2..1024^2 (--resolutions), 0/45/80 "
            "degrees: frame time, coverage mismatch, depth error, PSNR, miss rate against analytic; robust over epsilon (Fig. 12); "
            "--quick: terrain and car, 32^2 and 64^2, 45 degrees; --markdown, --csv, --plot",
            [&] { opt.report = true; });
    cl.flag("--layouts",
            "the city's 20 archetypes baked with cube6, box6 and auto: PSNR and coverage mismatch against the mesh at 45 and 80 degrees, "
            "bake time; --quick: 3 archetypes; --markdown",
            [&] { opt.layouts = true; });
    cl.flag("--bake", "bake time of a 100k-triangle mesh, cube6, 256^2 depth, 512^2 colour, split into GPU render and CPU precompute",
            [&] { opt.bake = true; });
    cl.flag("--fidelity",
            "each model given (files, or --corpus, --archetypes, --objects) baked with the defaults, its imposter against its mesh from "
            "14 directions (6 axes, 8 diagonals), same lights, supersampled: coverage mismatch, PSNR, 99th-percentile difference, depth "
            "error; --markdown, --csv",
            [&] { opt.fidelity = true; });
    cl.value("--town-scene", "<FILE>",
             "write a scene of corpus furniture in rooms (--corpus, --town-models, --town-placements) for osgreliefcity FILE --bench",
             text(opt.town.out));
    cl.value("--town-models", "<N>", "--town-scene: models spread over the corpus (default 12)", integer("--town-models", 1, 10000, opt.town.models));
    cl.value("--town-placements", "<N>", "--town-scene: placed objects (default 240)",
             integer("--town-placements", 1, 1000000, opt.town.placements));
    cl.value("--radius-png", "<FILE>",
             "picture of the safety radius (paper Fig. 12): rows terrain, grid, needles at 256^2; columns height, radius at e=0, 0.02, 0.1",
             text(opt.radiusPng));
    cl.value("--picture", "<FILE>", "PNG: meshes (left) beside their baked imposters (right)", text(opt.picture));
    // Common
    cl.flag(
        "--quick",
        "--cpu: 32^2 and 64^2 at 45 degrees, every 16th pixel; --fidelity: three corpus models (one city archetype if there is no corpus), 2x2 samples",
        [&] { opt.quick = true; });
    cl.flag("--check", "exit 1 unless every figure is finite and in range", [&] { opt.check = true; });
    cl.value("--csv", "<FILE>", "--cpu: one row per heightfield, resolution, angle, method, epsilon; --report, --fidelity: their tables",
             text(opt.csv));
    cl.value("--precompute-csv", "<FILE>", "--cpu: safety-radius precompute times", text(opt.precomputeCsv));
    cl.value("--markdown", "<FILE>", "also write the printed report (--cpu, --gpu, --report, ...) to FILE", text(opt.markdown));
    cl.value("--plot", "<FILE.png>", "--report: its figures plotted (gnuplot)", text(opt.plot));
    cl.value("--stride", "<N>", "--cpu: cast one ray per N x N pixels of the 800x600 image (default 4)",
             integer("--stride", 1, 1 << 20, opt.stride));
    cl.value("--threads", "<N>", "threads for the precompute (default: all)", integer("--threads", 1, 1 << 20, opt.threads));
    cl.value("--resolutions", "<LIST>", "e.g. 64,256 (default 32,64,128,256,512,1024,4096; 4096 only for robust, maxmip and analytic)",
             list("--resolutions", 1, 8192, opt.resolutions));
    cl.value("--angles", "<LIST>", "view angles from the vertical in degrees (default 0,45,80)", list("--angles", 0, 89, opt.angles));
    // Fidelity
    cl.value("--corpus", "<DIR>", "--fidelity: the models of DIR/manifest.tsv (./run.sh corpus), else every model file in DIR",
             text(opt.fid.corpus));
    cl.value("--archetypes", "<N>", "--fidelity: also the city's first N archetypes",
             integer("--archetypes", 1, 1 << 20, opt.fid.archetypes));
    cl.flag("--objects", "--fidelity: also the car and the statue", [&] { opt.fid.objects = true; });
    cl.value("--limit", "<N>", "--fidelity: N models spread evenly over the corpus and the files",
             integer("--limit", 1, 1 << 20, opt.fid.limit));
    cl.value("--sizes", "<LIST>", "--fidelity: bounding-sphere diameters in pixels (default 200; e.g. 100,200,400)",
             list("--sizes", 8, 4096, opt.fid.sizes));
    cl.value("--supersample", "<S>", "--fidelity: S x S samples per pixel, both images (default 4)",
             integer("--supersample", 1, 8, opt.fid.supersample));
    cl.value("--lights", "<L>", "--fidelity: headlight (osgviewer's default) or sun (a fixed sun and a fill light)",
             [&](const std::string& v) {
                 if (!parseFidelityLights(v, opt.fid.lights))
                     throw std::runtime_error("--lights expects headlight or sun, got '" + v + "'");
             });
    cl.value("--layout", "<L>", "--fidelity: bake with this layout instead of the default", [&](const std::string& v) {
        if (!parseBakeLayout(v, opt.fid.bake.layout)) throw std::runtime_error("--layout: unknown layout '" + v + "'");
    });
    cl.value("--hull-views", "<N>", "--fidelity: 6, 10 or 18 hull views instead of the default",
             integer("--hull-views", 6, 18, opt.fid.bake.hullViews));
    cl.flag("--no-carve", "--fidelity: bake hulls without their carve and cover (BakeOptions::carveResolution 0)", [&] { opt.fid.bake.carveResolution = 0; });
    cl.value("--depth-res", "<N>", "--fidelity: height texels per side instead of the default",
             integer("--depth-res", 1, 8192, opt.fid.bake.depthResolution));
    cl.value("--color-res", "<N>", "--fidelity: colour texels per side instead of the default",
             integer("--color-res", 1, 8192, opt.fid.bake.colorResolution));
    cl.value("--method", "<M>", "--fidelity: the imposter's method instead of the default", text(opt.fid.method));
    cl.value("--measure-size", "<PX>", "--fidelity: the bake's own measure (auto's choice, the verdict) at PX pixels across instead of the switch size (200)",
             integer("--measure-size", 8, 4096, opt.fid.bake.measureDiameter));
    cl.value("--measure-samples", "<S>", "--fidelity: the bake's own measure with S x S samples instead of 2",
             integer("--measure-samples", 1, 8, opt.fid.bake.measureSupersample));
    cl.value("--pictures", "<DIR>", "--fidelity: per model, its worst direction: mesh | imposter | difference x4", text(opt.fid.pictures));
    cl.value("--assets", "<DIR>", "--fidelity: reuse the bakes kept in DIR (keyed by the mesh as read, its texture paths included, every bake option, the "
             "library version and the bake revision, kBakeRevision), bake and keep the rest there",
             text(opt.fid.assets));
    cl.flag("--all-pictures", "--fidelity, with --pictures: every direction", [&] { opt.fid.allPictures = true; });
    cl.flag("--debug-views", "--fidelity: the imposter shows which of its views colours each pixel", [&] { opt.fid.debugViews = true; });
    cl.flag("--floor", "--fidelity: also each mesh at S x S against itself at 2S x 2S samples (the measure's own floor)",
            [&] { opt.fid.floor = true; });
    cl.flag("--off-grid", "--fidelity: the 14 directions turned off the axes (23 degrees about z, 17 about x)",
            [&] { opt.fid.offGrid = true; });
}

int main(int argc, char** argv)
{
    Options opt;
    osgReliefExamples::CommandLine cl(
        "osgreliefbench", "osgreliefbench --cpu|--gpu|--report|--layouts|--bake|--fidelity [MODEL...]|--town-scene FILE [options]",
        "osgRelief's benchmarks: the intersection methods on the CPU and in the shader, the layouts, the bake, "
        "and the imposters' fidelity to their meshes.");
    declareOptions(cl, opt);
    {
        std::string error;
        if (!cl.parse(argc, argv, opt.fid.models, error))
        {
            std::cerr << "osgreliefbench: " << error << "\n";
            return 2;
        }
    }
    if (cl.helpAsked())
    {
        cl.writeHelp(std::cout);
        return 0;
    }
    if (!opt.fid.models.empty() && !opt.fidelity)
    {
        std::cerr << "osgreliefbench: unexpected argument '" << opt.fid.models.front() << "' (model files go with --fidelity)\n";
        return 2;
    }
    if (!opt.radiusPng.empty())
    {
        try
        {
            if (const int rc = writeRadiusPicture(opt.radiusPng, opt.threads)) return rc;
        }
        catch (const std::exception& e)
        {
            std::cerr << "osgreliefbench: " << e.what() << "\n";
            return 1;
        }
        if (!opt.cpu) return 0;
    }
    if (!opt.town.out.empty())
    {
        TownSceneOptions t = opt.town;
        t.corpus = opt.fid.corpus;
        return writeTownScene(t);
    }
    if (!opt.picture.empty())
    {
        if (const int rc = writePicture(opt.picture)) return rc;
        if (!opt.cpu && !opt.bake) return 0;
    }
    if (opt.report)
    {
        ReportOptions r;
        r.quick = opt.quick;
        r.resolutions = opt.resolutions;
        r.markdown = opt.markdown;
        r.csv = opt.csv;
        r.plot = opt.plot;
        try
        {
            return runReport(r);
        }
        catch (const std::exception& e)
        {
            std::cerr << "osgreliefbench: " << e.what() << "\n";
            return 1;
        }
    }
    if (opt.fidelity)
    {
        FidelityBenchOptions f = opt.fid;
        f.markdown = opt.markdown;
        f.csv = opt.csv;
        f.check = opt.check;
        if (opt.quick)
        {
            if (f.limit == 0) f.limit = 3;
            f.corpusIfPresent = true;
            // A city archetype stands in where there is no corpus (the city's own tests measure
            // the archetypes; its bake is the longest of the four, 70 s of CI's time).
            const bool corpus = !f.corpus.empty() && std::filesystem::exists(std::filesystem::path(f.corpus) / "manifest.tsv");
            if (f.archetypes == 0 && !corpus) f.archetypes = 1;
            f.supersample = std::min(f.supersample, 2);
        }
        try
        {
            return runFidelity(f);
        }
        catch (const std::exception& e)
        {
            std::cerr << "osgreliefbench: " << e.what() << "\n";
            return 1;
        }
    }
    if (opt.layouts)
    {
        ReportOptions r;
        r.quick = opt.quick;
        r.markdown = opt.markdown;
        try
        {
            return runLayouts(r);
        }
        catch (const std::exception& e)
        {
            std::cerr << "osgreliefbench: " << e.what() << "\n";
            return 1;
        }
    }
    if (opt.gpu)
    {
        if (const int rc = runGpu(opt)) return rc;
        if (!opt.cpu && !opt.bake) return 0;
    }
    if (opt.bake)
    {
        if (const int rc = runBake(opt)) return rc;
        if (!opt.cpu) return 0;
    }
    if (!opt.cpu)
    {
        std::cerr
            << "osgreliefbench: choose a report: --cpu, --report, --layouts, --gpu, --bake or --fidelity (--help lists the options)\n";
        return 2;
    }
    try
    {
        return runCpu(opt);
    }
    catch (const std::exception& e)
    {
        std::cerr << "osgreliefbench: " << e.what() << "\n";
        return 1;
    }
}
