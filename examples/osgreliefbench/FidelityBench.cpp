// osgreliefbench --fidelity: does the default imposter look like its mesh where ReliefLOD shows
// it, from every side? Bakes each model as a user would (the baker's defaults), then renders mesh
// and imposter with the same camera and lights from the 14 directions of FidelityMeter,
// supersampled, and compares them. Markdown, CSV and, per model, a picture of its worst direction.
#include "FidelityBench.h"

#include "../common/ReportIO.h"
#include "../common/SceneIO.h"
#include "../common/WritePng.h"

#include "City.h"
#include "Objects.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLODBuilder>
#include <osgRelief/Version>

#include <osg/ComputeBoundsVisitor>
#include <osg/Material>
#include <osg/MatrixTransform>
#include <osgDB/ReadFile>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <sstream>

using namespace osgRelief;

namespace {

struct Model
{
    std::string name, category, path;
    osg::ref_ptr<osg::Node> generated; ///< archetypes and own objects
    std::string catalogue;             ///< the manifest's second column (the source: a sweethome3d catalogue, crrcsim, assimp)
};

struct Result
{
    Model model;
    std::string error;
    unsigned triangles = 0;
    std::string layout;
    int views = 0;
    double bakeSeconds = 0.0;
    std::size_t bytes = 0;    ///< the .relief file (deflated, the current version)
    std::size_t gpuBytes = 0; ///< the imposter's textures on the GPU (ReliefImposter::getTextureBytes)
    std::map<int, FidelitySummary> bySize;
    FidelitySummary floor; ///< --floor: the mesh at S x S against itself at 2S x 2S (directions empty without)
};

std::string num(double v, int precision)
{
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    std::ostringstream s;
    s << std::fixed << std::setprecision(precision) << v;
    return s.str();
}

double median(std::vector<double> v)
{
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool isModelFile(const std::filesystem::path& p)
{
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    for (const char* x : {".obj", ".ac", ".glb", ".gltf", ".ply", ".3ds", ".osgt", ".osgb", ".osg", ".ive", ".stl", ".lwo", ".dae", ".fbx"})
        if (e == x) return true;
    return false;
}

bool corpusModels(const std::string& dir, std::vector<Model>& out, std::string& error)
{
    namespace fs = std::filesystem;
    const fs::path manifest = fs::path(dir) / "manifest.tsv";
    if (fs::exists(manifest))
    {
        std::ifstream in(manifest);
        int line = 0;
        for (std::string row; std::getline(in, row);)
        {
            ++line;
            if (row.empty()) continue;
            std::vector<std::string> f;
            std::stringstream s(row);
            for (std::string x; std::getline(s, x, '\t');) f.push_back(x);
            if (f.size() < 3)
            {
                error =
                    manifest.string() + ": line " + std::to_string(line) + ": expected path, catalogue, category, ... separated by tabs";
                return false;
            }
            Model m;
            m.path = (fs::path(dir) / f[0]).string();
            m.name = fs::path(f[0]).stem().string();
            m.category = f[2];
            m.catalogue = f[1];
            out.push_back(m);
        }
        return true;
    }
    std::error_code ec;
    std::vector<fs::path> found;
    for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
        if (it->is_regular_file() && isModelFile(it->path())) found.push_back(it->path());
    if (ec)
    {
        error = dir + ": " + ec.message();
        return false;
    }
    std::sort(found.begin(), found.end());
    for (const fs::path& p : found) out.push_back({p.stem().string(), p.parent_path().filename().string(), p.string(), nullptr, ""});
    if (found.empty()) error = dir + ": no manifest.tsv and no model files (obj, ac, glb, gltf, ply, 3ds, osgt, osgb, ...)";
    return !found.empty();
}

// The city's archetypes carry per-vertex colours; a user would show them as AC3D and OBJ
// readers do, with the material's colour mode taking the vertex colour.
osg::ref_ptr<osg::Node> vertexColored(osg::Node* mesh)
{
    osg::ref_ptr<osg::Group> g = new osg::Group;
    osg::ref_ptr<osg::Material> m = new osg::Material;
    m->setColorMode(osg::Material::AMBIENT_AND_DIFFUSE);
    g->getOrCreateStateSet()->setAttributeAndModes(m.get());
    g->addChild(mesh);
    return g;
}

// Mesh | imposter | colour difference x4 | depth difference (white: 5% of the bounding-sphere
// diameter or more; red where only the mesh covers the pixel centre: missing; blue where only
// the imposter does: extra), rows
// from the top, 8 bits: cropped to what either covers (with a margin) and enlarged by whole
// pixels to about 400 rows, so that the error shows.
bool writeWorstPicture(const std::string& path, const FidelityImage& a, const FidelityImage& b, double diameter)
{
    int x0 = a.width, y0 = a.height, x1 = -1, y1 = -1;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
        {
            const std::size_t i = std::size_t(y) * a.width + x;
            if (a.coverage[i] > 0.0f || b.coverage[i] > 0.0f)
            {
                x0 = std::min(x0, x);
                y0 = std::min(y0, y);
                x1 = std::max(x1, x);
                y1 = std::max(y1, y);
            }
        }
    if (x1 < 0)
    {
        x0 = y0 = 0;
        x1 = a.width - 1;
        y1 = a.height - 1;
    }
    x0 = std::max(0, x0 - 4);
    y0 = std::max(0, y0 - 4);
    x1 = std::min(a.width - 1, x1 + 4);
    y1 = std::min(a.height - 1, y1 + 4);
    const int cw = x1 - x0 + 1, ch = y1 - y0 + 1;
    const int zoom = std::clamp(400 / std::max(cw, ch), 1, 8);
    const int w = cw * zoom, h = ch * zoom, gap = 4, panels = 4, W = panels * w + (panels - 1) * gap;
    std::vector<unsigned char> px(std::size_t(W) * h * 3, 255);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
        {
            const std::size_t i = std::size_t(y0 + y / zoom) * a.width + x0 + x / zoom;
            const std::size_t row = std::size_t(h - 1 - y) * W;
            float depth[3] = {0.0f, 0.0f, 0.0f};
            const bool da = i < a.distance.size() && a.distance[i] >= 0.0f, db = i < b.distance.size() && b.distance[i] >= 0.0f;
            if (da && db) std::fill(depth, depth + 3, float(std::fabs(a.distance[i] - b.distance[i]) / (0.05 * diameter)));
            else if (da != db) depth[da ? 0 : 2] = 1.0f;
            for (int k = 0; k < 3; ++k)
            {
                const float d = 4.0f * std::fabs(a.rgb[3 * i + k] - b.rgb[3 * i + k]);
                const float c[panels] = {a.rgb[3 * i + k], b.rgb[3 * i + k], d, depth[k]};
                for (int col = 0; col < panels; ++col)
                    px[(row + col * (w + gap) + x) * 3 + k] = (unsigned char)std::lround(255.0 * std::clamp(double(c[col]), 0.0, 1.0));
            }
        }
    return osgReliefExamples::writePng("osgreliefbench", path, W, h, 3, px);
}

// Horizontal slices of a depth hull (white inside every view's solid, grey inside all but one),
// for looking at what the views carve: 8 slices from the bottom of the bounds to the top.
void writeHullSlices(const std::string& path, const ReliefAsset& asset)
{
    const int n = 160, slices = 8, gap = 4, W = slices * n + (slices - 1) * gap;
    std::vector<unsigned char> px(std::size_t(W) * n * 3, 40);
    const glm::dvec3 lo = asset.boundsMin, hi = asset.boundsMax;
    for (int s = 0; s < slices; ++s)
    {
        const double z = lo.z + (hi.z - lo.z) * (s + 0.5) / slices;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i)
            {
                const glm::dvec3 p(lo.x + (hi.x - lo.x) * (i + 0.5) / n, lo.y + (hi.y - lo.y) * (j + 0.5) / n, z);
                int outside = 0;
                for (std::size_t k = 0; k < asset.ownViewCount(); ++k)
                {
                    const ReliefView& v = asset.views[k];
                    const glm::dvec4 q = v.worldToNormalized * glm::dvec4(p, 1.0);
                    if (q.z > v.heights.sampleUV(q.x, q.y)) ++outside;
                }
                const unsigned char c = outside == 0 ? 255 : outside == 1 ? 120 : 40;
                const std::size_t o = (std::size_t(n - 1 - j) * W + s * (n + gap) + i) * 3;
                px[o] = px[o + 1] = px[o + 2] = c;
            }
    }
    osgReliefExamples::writePng("osgreliefbench", path, W, n, 3, px);
}

std::string directionName(const osg::Vec3d& d)
{
    std::ostringstream s;
    auto c = [&](double v, char axis) {
        if (std::fabs(v) < 1e-9) return;
        s << (v > 0 ? '+' : '-') << axis;
    };
    c(d.x(), 'x');
    c(d.y(), 'y');
    c(d.z(), 'z');
    return s.str();
}

std::string safeName(std::string s)
{
    for (char& c : s)
        if (!std::isalnum((unsigned char)c) && c != '-' && c != '_') c = '_';
    return s;
}

// --assets: a model's bake under the run's options, kept as `<key>.relief` with its layout and bake
// time beside it in `<key>.txt`; the key is ReliefLODBuilder's (the mesh and every bake option).
// Taken from the mesh as read, before the bake or a measure draws it (drawing changes what OSG
// writes of it: the textures' images).
std::string cachedBakeStem(const FidelityBenchOptions& opt, osg::Node* mesh)
{
    ReliefLODBuilderOptions b;
    b.bake = opt.bake;
    b.threshold = 0.0; // the bake options as given
    std::ostringstream name;
    name << std::hex << std::setw(16) << std::setfill('0') << ReliefLODBuilder(b).contentKey(mesh);
    return (std::filesystem::path(opt.assets) / name.str()).string();
}

bool readCachedBake(const std::string& stem, ReliefAsset& asset, std::string& layout, double& bakeSeconds)
{
    const std::string path = stem + ".relief";
    std::ifstream side(stem + ".txt");
    std::string error;
    if (!std::filesystem::exists(path) || !(side >> bakeSeconds >> std::ws) || !std::getline(side, layout) || layout.empty()) return false;
    if (!readReliefAsset(path, asset, error))
    {
        std::cerr << "osgreliefbench:   " << error << " (baked again)\n";
        return false;
    }
    return true;
}

bool writeCachedBake(const std::string& stem, const ReliefAsset& asset, const std::string& layout, double bakeSeconds, std::string& error)
{
    // The asset first (written to a temporary and renamed), its side file last: a side file
    // always names a whole asset.
    if (!writeReliefAsset(asset, stem + ".relief", error)) return false;
    std::ostringstream side;
    side << std::setprecision(6) << bakeSeconds << " " << layout << "\n";
    if (!osgReliefExamples::writeAtomically("osgreliefbench", stem + ".txt", side.str()))
    {
        error = "cannot write " + stem + ".txt";
        return false;
    }
    return true;
}

// The models --fidelity measures (files, the corpus, the city's archetypes, the own objects),
// in order: 0, or the exit code after saying why there are none.
int fidelityModels(const FidelityBenchOptions& opt, std::vector<Model>& models)
{
    namespace fs = std::filesystem;
    std::string error;
    if (!opt.corpus.empty() && opt.corpusIfPresent && !fs::exists(fs::path(opt.corpus) / "manifest.tsv"))
        std::cerr << "osgreliefbench: --corpus: " << opt.corpus << " holds no corpus (./run.sh corpus fetches it); measuring without it\n";
    else if (!opt.corpus.empty() && !corpusModels(opt.corpus, models, error))
    {
        std::cerr << "osgreliefbench: --corpus: " << error << " (./run.sh corpus fetches the corpus)\n";
        return 1;
    }
    for (const std::string& p : opt.models)
        models.push_back({fs::path(p).stem().string(), fs::path(p).parent_path().filename().string(), p, nullptr, ""});
    // --limit N: N models spread evenly over the list (the corpus is sorted by catalogue and
    // category, so the first N would all be of one kind).
    if (opt.limit > 0 && int(models.size()) > opt.limit)
    {
        std::vector<Model> spread;
        for (int k = 0; k < opt.limit; ++k) spread.push_back(models[std::size_t(k) * models.size() / std::size_t(opt.limit)]);
        models = std::move(spread);
    }
    for (int a = 0; a < opt.archetypes; ++a)
        models.push_back({"archetype-" + std::to_string(a), "city", "",
                          vertexColored(osgReliefScenes::buildArchetypeMesh(osgReliefScenes::archetypeParams(a)).get()), "city"});
    if (opt.objects)
        for (const char* name : {"car", "statue"}) models.push_back({name, "own", "", osgReliefScenes::object(name).get(), "own"});
    if (models.empty())
    {
        std::cerr << "osgreliefbench: --fidelity: no models (give files, --corpus DIR, --archetypes N or --objects)\n";
        return 2;
    }
    return 0;
}

// What the measure of every model shares, and what it learns on the way.
struct FidelityRun
{
    FidelityRun(const FidelityBenchOptions& o, Method m, osg::ref_ptr<HeadlessContext> c) : opt(o), method(m), ctx(std::move(c)) {}
    const FidelityBenchOptions& opt;
    Method method;
    osg::ref_ptr<HeadlessContext> ctx;
    std::map<int, osg::ref_ptr<FidelityMeter>> meters; ///< per --sizes diameter
    int mainSize = 200;                                ///< the size of the table, the pictures and the floor
    osg::ref_ptr<FidelityMeter> finer;                 ///< --floor: the main size at twice the samples
    int reused = 0;                                    ///< bakes read from --assets
    bool finite = true, selfCheck = true;
    std::string selfCheckText;
};

// One model: read (or take) the mesh, bake it (or read its bake from --assets), measure its
// imposter at every size, write its pictures. A failure is the Result's error.
Result measureModel(FidelityRun& run, const Model& model, bool first)
{
    namespace fs = std::filesystem;
    std::string error;
    Result r;
    r.model = model;
    osg::ref_ptr<osg::Node> mesh = r.model.generated.valid() ? r.model.generated : osgDB::readRefNodeFile(r.model.path);
    if (!mesh)
    {
        r.error = "cannot read " + r.model.path + " (" + osgReliefExamples::unreadableWhy(r.model.path) + ")";
        std::cerr << "osgreliefbench:   " << r.model.name << ": " << r.error << "\n";
        return r;
    }
    r.triangles = osgReliefScenes::countTriangles(*mesh);
    ReliefAsset asset;
    std::string layout;
    const std::string stem = run.opt.assets.empty() ? std::string() : cachedBakeStem(run.opt, mesh.get());
    if (!stem.empty() && readCachedBake(stem, asset, layout, r.bakeSeconds))
    {
        ++run.reused;
        std::cerr << "osgreliefbench:   " << r.model.name << ": the bake from " << run.opt.assets << "\n";
    }
    else
    {
        BakeReport report;
        const auto bakeStart = std::chrono::steady_clock::now();
        if (!ReliefBaker(run.ctx.get()).bake(mesh.get(), run.opt.bake, asset, report, error))
        {
            r.error = "bake failed: " + error;
            std::cerr << "osgreliefbench:   " << r.model.name << ": " << r.error << "\n";
            return r;
        }
        r.bakeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - bakeStart).count();
        layout = report.layout;
        if (!stem.empty() && !writeCachedBake(stem, asset, layout, r.bakeSeconds, error))
            std::cerr << "osgreliefbench:   " << r.model.name << ": not kept in " << run.opt.assets << ": " << error << "\n";
    }
    r.bytes = encodeReliefAsset(asset).size();
    r.layout = layout + (asset.seeThrough ? " + see-through" : "");
    r.views = int(asset.ownViewCount());
    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
    if (!imposter->setAsset(asset, error))
    {
        r.error = "imposter: " + error;
        std::cerr << "osgreliefbench:   " << r.model.name << ": " << r.error << "\n";
        return r;
    }
    r.gpuBytes = imposter->getTextureBytes();
    if (!run.opt.pictures.empty() && run.opt.allPictures && asset.combine == ReliefAsset::Combine::Intersection)
        writeHullSlices((fs::path(run.opt.pictures) / (safeName(r.model.name) + "_hull_slices.png")).string(), asset);
    imposter->setMethod(run.method);
    imposter->setOutputView(run.opt.debugViews);
    if (run.finer.valid())
    {
        // The floor: the mesh sampled S x S against the mesh sampled 2S x 2S.
        FidelityMeter& coarse = *run.meters[run.mainSize];
        const osg::BoundingSphere bs = FidelityMeter::frame(mesh.get());
        const std::vector<osg::Vec3d> dirs = coarse.options().directions.empty() ? fidelityDirections() : coarse.options().directions;
        std::vector<FidelityImage> fine;
        for (const osg::Vec3d& d : dirs) fine.push_back(run.finer->shoot(mesh.get(), bs, d));
        run.finer->release(mesh.get());
        for (std::size_t k = 0; k < dirs.size(); ++k)
        {
            FidelityFigures f = FidelityMeter::compare(fine[k], coarse.shoot(mesh.get(), bs, dirs[k]), 2.0 * bs.radius());
            f.direction = dirs[k];
            r.floor.directions.push_back(f);
        }
        // (Not released on `coarse`: its measure below draws the mesh again and releases it at its
        // end; a node released on a meter and then drawn by it again crashed llvmpipe.)
        r.floor.summarise();
        std::cerr << "osgreliefbench:   " << r.model.name << ": floor (the mesh at " << run.opt.supersample << "x" << run.opt.supersample
                  << " against " << 2 * run.opt.supersample << "x" << 2 * run.opt.supersample << "): " << r.floor.text() << "\n";
    }
    for (int size : run.opt.sizes)
    {
        std::vector<std::pair<FidelityImage, FidelityImage>> images;
        const FidelitySummary s = run.meters[size]->measure(mesh.get(), imposter.get(), &images);
        for (const FidelityFigures& f : s.directions)
            run.finite = run.finite && (std::isfinite(f.psnr) || f.psnr > 0) && std::isfinite(f.coverageMismatch) && std::isfinite(f.p99) &&
                std::isfinite(f.depthError);
        r.bySize[size] = s;
        if (!run.opt.pictures.empty() && size == run.mainSize && !images.empty())
        {
            const std::string png = (fs::path(run.opt.pictures) / (safeName(r.model.name) + ".png")).string();
            writeWorstPicture(png, images[s.worstDirection].first, images[s.worstDirection].second,
                              2.0 * FidelityMeter::frame(mesh.get()).radius());
            if (run.opt.allPictures)
                for (std::size_t d = 0; d < images.size(); ++d)
                    writeWorstPicture((fs::path(run.opt.pictures) /
                                       (safeName(r.model.name) + "_" + safeName(directionName(s.directions[d].direction)) + ".png"))
                                          .string(),
                                      images[d].first, images[d].second, 2.0 * FidelityMeter::frame(mesh.get()).radius());
        }
    }
    if (run.opt.check && first)
    {
        // The measure itself: the mesh against itself must be exact. Last: the measure releases
        // the mesh's GL objects on its meter, and a node released on a meter and then drawn by
        // it again crashes llvmpipe.
        const FidelitySummary self = run.meters[run.mainSize]->measure(mesh.get(), mesh.get());
        run.selfCheck = self.worstCoverageMismatch == 0.0 && std::isinf(self.worstPsnr);
        run.selfCheckText = "self-check (" + r.model.name + " against itself, 14 directions): coverage mismatch " +
            num(100.0 * self.worstCoverageMismatch, 4) + "% worst, PSNR " + num(self.worstPsnr, 1) + " dB worst";
    }
    const FidelitySummary& m = r.bySize[run.mainSize];
    std::cerr << "osgreliefbench:   " << r.model.name << ": " << r.layout << ", " << m.text() << ", bake " << num(r.bakeSeconds, 1)
              << " s\n";
    return r;
}

// The report: the aggregates per size against the targets, the table per model, the floor.
std::string fidelityMarkdown(const FidelityRun& run, const std::vector<Result>& results)
{
    std::ostringstream md;
    md << "Fidelity: the default bake (" << bakeLayoutName(run.opt.bake.layout) << ", " << run.opt.bake.depthResolutionUsed() << "^2 heights, "
       << run.opt.bake.colorResolution << "^2 colour) of each model, drawn by " << run.opt.method << ", against its mesh; the same camera and "
       << "lights (" << fidelityLightsName(run.opt.lights) << "), the bounding sphere D px across, 14 directions ("
       << (run.opt.offGrid ? "6 axes and 8 diagonals turned by 23 degrees about z and 17 about x" : "6 axes, 8 diagonals") << "), "
       << run.opt.supersample << "x" << run.opt.supersample << " samples per pixel. Renderer: " << run.ctx->description()
       << ". Machine: " << osgReliefExamples::machineDescription() << ". osgRelief " << osgReliefGetVersion() << ".\n\n";
    if (!run.opt.assets.empty())
        md << "Bakes: " << run.reused << " of " << results.size() << " read from " << run.opt.assets
           << " (their bake times are those of the run that baked them), the rest baked in this run and kept there.\n\n";
    for (int size : run.opt.sizes)
    {
        std::vector<double> psnr, cov;
        int over25 = 0, over5 = 0, n = 0;
        for (const Result& r : results)
        {
            auto it = r.bySize.find(size);
            if (it == r.bySize.end()) continue;
            ++n;
            psnr.push_back(it->second.medianPsnr);
            cov.push_back(it->second.medianCoverageMismatch);
            over25 += it->second.medianPsnr >= 25.0;
            over5 += it->second.worstCoverageMismatch > 0.05;
        }
        const double mp = median(psnr), mc = median(cov), share = n ? double(over25) / n : 0.0;
        md << "D = " << size << " px, " << n << " models (" << (results.size() - std::size_t(n)) << " failed):\n"
           << "- median over models of the per-model median PSNR: " << num(mp, 1)
           << " dB (target at least 30: " << (mp >= 30.0 ? "met" : "NOT met") << ")\n"
           << "- models whose median PSNR is at least 25 dB: " << over25 << " of " << n << ", " << num(100.0 * share, 0)
           << "% (target at least 90%: " << (share >= 0.9 ? "met" : "NOT met") << ")\n"
           << "- median over models of the per-model median coverage mismatch: " << num(100.0 * mc, 2)
           << "% (target at most 1%: " << (mc <= 0.01 ? "met" : "NOT met") << ")\n"
           << "- models with a direction above 5% coverage mismatch: " << over5 << " (target 0: " << (over5 == 0 ? "met" : "NOT met")
           << ")\n\n";
    }
    if (!run.selfCheckText.empty()) md << run.selfCheckText << (run.selfCheck ? " (as it must be)" : " (WRONG: the measure is broken)") << "\n\n";
    md << "Per model at D = " << run.mainSize << " px: PSNR over the union of covered pixels (median / worst direction), coverage "
       << "mismatch over the union (median / worst), 99th-percentile difference (0-255, median), depth error (mean, % of the "
       << "bounding-box diagonal, median), PSNR over the pixels both cover fully (shading and colour alone, median), the share "
       << "of the squared error on partly covered pixels (silhouettes, median).\n\n"
       << "| model | category | triangles | layout (views) | bake s | asset MB | GPU MB | PSNR dB | coverage mismatch % | p99 | depth % | interior dB | edge share % | worst direction |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Result& r : results)
    {
        md << "| " << r.model.name << " | " << r.model.category << " | ";
        auto it = r.bySize.find(run.mainSize);
        if (!r.error.empty() || it == r.bySize.end())
        {
            md << r.triangles << " | failed: " << r.error << " | | | | | | | | | | |\n";
            continue;
        }
        const FidelitySummary& s = it->second;
        md << r.triangles << " | " << r.layout << " (" << r.views << ") | " << num(r.bakeSeconds, 1) << " | " << num(r.bytes / 1e6, 2)
           << " | " << num(r.gpuBytes / 1e6, 2) << " | " << num(s.medianPsnr, 1) << " / " << num(s.worstPsnr, 1) << " | " << num(100.0 * s.medianCoverageMismatch, 2) << " / "
           << num(100.0 * s.worstCoverageMismatch, 2) << " | " << num(s.medianP99, 0) << " | " << num(100.0 * s.medianDepthError, 2)
           << " | " << num(s.medianInteriorPsnr, 1) << " | " << num(100.0 * s.medianEdgeShare, 0) << " | "
           << directionName(s.directions[s.worstDirection].direction) << " |\n";
    }
    if (run.finer.valid())
    {
        md << "\nThe measure's floor at D = " << run.mainSize << " px (--floor): each mesh at " << run.opt.supersample << "x" << run.opt.supersample
           << " samples against itself at " << 2 * run.opt.supersample << "x" << 2 * run.opt.supersample
           << ", coverage mismatch % and PSNR dB (median / worst direction): what sampling alone gives, beside the imposter's "
           << "coverage mismatch %.\n\n"
           << "| model | floor coverage mismatch % | floor PSNR dB | imposter's coverage mismatch % |\n|---|---|---|---|\n";
        for (const Result& r : results)
        {
            if (r.floor.directions.empty()) continue;
            auto it = r.bySize.find(run.mainSize);
            md << "| " << r.model.name << " | " << num(100.0 * r.floor.medianCoverageMismatch, 2) << " / "
               << num(100.0 * r.floor.worstCoverageMismatch, 2) << " | " << num(r.floor.medianPsnr, 1) << " / " << num(r.floor.worstPsnr, 1)
               << " | "
               << (it == r.bySize.end() ? std::string("failed")
                                        : num(100.0 * it->second.medianCoverageMismatch, 2) + " / " + num(100.0 * it->second.worstCoverageMismatch, 2))
               << " |\n";
        }
    }
    return md.str();
}

// Every figure, a row per model, size and direction.
std::string fidelityCsv(const std::vector<Result>& results)
{
    std::ostringstream csv;
    csv << "model,category,triangles,layout,views,bake_s,asset_bytes,gpu_bytes,diameter_px,direction,dx,dy,dz,coverage_mismatch,psnr_db,p99,depth_error,interior_psnr_db,edge_share\n";
    for (const Result& r : results)
        for (const auto& [size, s] : r.bySize)
            for (const FidelityFigures& f : s.directions)
                csv << r.model.name << "," << r.model.category << "," << r.triangles << "," << r.layout << "," << r.views << ","
                    << num(r.bakeSeconds, 3) << "," << r.bytes << "," << r.gpuBytes << "," << size << "," << directionName(f.direction) << ","
                    << num(f.direction.x(), 4) << "," << num(f.direction.y(), 4) << "," << num(f.direction.z(), 4) << ","
                    << num(f.coverageMismatch, 6) << "," << num(f.psnr, 3) << "," << num(f.p99, 1) << "," << num(f.depthError, 6) << ","
                    << num(f.interiorPsnr, 3) << "," << num(f.edgeShare, 4) << "\n";
    return csv.str();
}

}

int runFidelity(const FidelityBenchOptions& opt)
{
    namespace fs = std::filesystem;
    const auto start = std::chrono::steady_clock::now();
    Method method;
    if (!parseMethod(opt.method, method))
    {
        std::cerr << "osgreliefbench: --method: unknown method '" << opt.method << "'\n";
        return 2;
    }
    std::vector<Model> models;
    if (const int rc = fidelityModels(opt, models)) return rc;
    std::string error;
    for (const auto& [option, dir] : {std::pair<const char*, std::string>{"--pictures", opt.pictures}, {"--assets", opt.assets}})
    {
        if (dir.empty()) continue;
        std::error_code ec;
        fs::create_directories(dir, ec);
        if (ec || !fs::is_directory(dir))
        {
            std::cerr << "osgreliefbench: " << option << ": cannot create " << dir << ": " << ec.message() << "\n";
            return 1;
        }
    }

    FidelityRun run(opt, method, HeadlessContext::create(error));
    if (!run.ctx)
    {
        std::cerr << "osgreliefbench: " << error << "\n";
        return 1;
    }
    for (int size : opt.sizes)
    {
        FidelityOptions fo;
        fo.diameter = size;
        fo.supersample = opt.supersample;
        fo.lights = opt.lights;
        if (opt.offGrid) fo.directions = fidelityDirectionsOffGrid();
        run.meters[size] = new FidelityMeter(run.ctx.get(), fo);
    }
    run.mainSize = std::find(opt.sizes.begin(), opt.sizes.end(), 200) != opt.sizes.end() ? 200 : opt.sizes.front();
    if (opt.floor)
    {
        FidelityOptions fo = run.meters[run.mainSize]->options();
        fo.supersample = 2 * opt.supersample;
        fo.depth = false;
        run.finer = new FidelityMeter(run.ctx.get(), fo);
    }

    std::vector<Result> results;
    for (std::size_t k = 0; k < models.size(); ++k)
    {
        std::cerr << "osgreliefbench: fidelity " << k + 1 << "/" << models.size() << ": " << models[k].name << " (" << models[k].category
                  << ")\n";
        results.push_back(measureModel(run, models[k], k == 0));
    }
    int measured = 0;
    for (int size : opt.sizes)
        measured = std::max(measured, int(std::count_if(results.begin(), results.end(), [&](const Result& r) { return r.bySize.count(size) > 0; })));
    std::string md = fidelityMarkdown(run, results);
    md += "\nWhole run: " + num(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0) + " s.\n";
    std::cout << md << std::flush;
    if (!opt.markdown.empty() && !osgReliefExamples::writeAtomically("osgreliefbench", opt.markdown, md)) return 1;
    if (!opt.csv.empty() && !osgReliefExamples::writeAtomically("osgreliefbench", opt.csv, fidelityCsv(results))) return 1;
    if (opt.check)
    {
        if (measured == 0)
        {
            std::cerr << "osgreliefbench: --check: no model was measured\n";
            return 1;
        }
        if (!run.finite)
        {
            std::cerr << "osgreliefbench: --check: a figure is not finite\n";
            return 1;
        }
        if (!run.selfCheck)
        {
            std::cerr << "osgreliefbench: --check: " << run.selfCheckText << "\n";
            return 1;
        }
        std::cerr << "osgreliefbench: --check: " << measured << " models measured, every figure finite, the self-check exact\n";
    }
    return measured > 0 ? 0 : 1;
}

int writeTownScene(const TownSceneOptions& opt)
{
    namespace fs = std::filesystem;
    std::string error;
    std::vector<Model> all;
    if (opt.corpus.empty()) error = "--town-scene needs --corpus DIR (./run.sh corpus fetches it)";
    else if (corpusModels(opt.corpus, all, error) && all.empty()) error = opt.corpus + ": no models";
    // Furniture: the corpus's other sources (model aircraft, whole scenes with floors and lights)
    // are left out where the corpus has furniture.
    std::vector<Model> furniture;
    for (const Model& m : all)
        if (m.catalogue != "crrcsim" && m.catalogue != "assimp") furniture.push_back(m);
    if (!furniture.empty()) all = furniture;
    if (!error.empty() || !osgReliefExamples::checkSceneOutput(opt.out, error))
    {
        std::cerr << "osgreliefbench: " << error << "\n";
        return 2;
    }
    // Models spread evenly over the corpus (sorted by catalogue and category), each read once,
    // put on its base at the origin; unreadable ones are said and skipped.
    struct Piece
    {
        std::string name;
        osg::ref_ptr<osg::Node> node;
        double radius = 0.0;
    };
    std::vector<Piece> pieces;
    const int wanted = std::max(1, std::min(opt.models, int(all.size())));
    for (int k = 0; k < wanted; ++k)
    {
        const Model& m = all[std::size_t(k) * all.size() / std::size_t(wanted)];
        osg::ref_ptr<osg::Node> n = osgDB::readRefNodeFile(m.path);
        osg::ComputeBoundsVisitor cb;
        if (n) n->accept(cb);
        if (!n || !cb.getBoundingBox().valid())
        {
            std::cerr << "osgreliefbench: " << m.path << ": cannot be read; left out of the town\n";
            continue;
        }
        const osg::BoundingBox& b = cb.getBoundingBox();
        osg::ref_ptr<osg::MatrixTransform> base = new osg::MatrixTransform(osg::Matrix::translate(-b.center().x(), -b.center().y(), -b.zMin()));
        base->setName(m.name);
        base->addChild(n.get());
        pieces.push_back({m.name, base, b.radius()});
    }
    if (pieces.empty())
    {
        std::cerr << "osgreliefbench: no model of " << opt.corpus << " could be read\n";
        return 1;
    }
    double spot = 0.0;
    for (const Piece& p : pieces) spot = std::max(spot, 2.2 * p.radius);
    // The last two models (when there are four or more) are placed once; the first is also
    // placed as an equal deep copy every tenth time (equal content: one bake).
    const std::size_t shared = pieces.size() >= 4 ? pieces.size() - 2 : pieces.size();
    osg::ref_ptr<osg::Node> copy = static_cast<osg::Node*>(pieces.front().node->clone(osg::CopyOp::DEEP_COPY_ALL));
    std::mt19937 rng(opt.seed);
    std::uniform_real_distribution<double> turn(0.0, 2.0 * osg::PI), jitter(-0.1, 0.1);
    osg::ref_ptr<osg::Group> root = new osg::Group;
    root->setName("osgRelief town: " + std::to_string(pieces.size()) + " corpus models");
    const int perRoom = 9, rooms = (opt.placements + perRoom - 1) / perRoom, roomsPerRow = std::max(1, int(std::ceil(std::sqrt(double(rooms)))));
    int placed = 0;
    std::vector<int> uses(pieces.size(), 0);
    for (int r = 0; r < rooms; ++r)
    {
        osg::ref_ptr<osg::MatrixTransform> room = new osg::MatrixTransform(
            osg::Matrix::translate((r % roomsPerRow) * 3.6 * spot, (r / roomsPerRow) * 3.6 * spot, 0.0));
        room->setName("room " + std::to_string(r + 1));
        for (int k = 0; k < perRoom && placed < opt.placements; ++k, ++placed)
        {
            std::size_t which = std::size_t(placed) % shared;
            if (shared < pieces.size() && placed == opt.placements / 3) which = shared;
            if (shared < pieces.size() && placed == 2 * opt.placements / 3) which = shared + 1;
            osg::Node* node = which == 0 && placed % 10 == 5 ? copy.get() : pieces[which].node.get();
            ++uses[which];
            osg::ref_ptr<osg::MatrixTransform> t = new osg::MatrixTransform(
                osg::Matrix::rotate(turn(rng), osg::Z_AXIS) *
                osg::Matrix::translate(((k % 3) + jitter(rng)) * spot, ((k / 3) + jitter(rng)) * spot, 0.0));
            t->setName(pieces[which].name + " " + std::to_string(uses[which]));
            t->addChild(node);
            room->addChild(t.get());
        }
        root->addChild(room.get());
    }
    const std::uintmax_t bytes = osgReliefExamples::writeSceneAtomically(*root, opt.out, error);
    if (bytes == 0)
    {
        std::cerr << "osgreliefbench: " << error << "\n";
        return 1;
    }
    std::cout << "town: " << placed << " placements of " << pieces.size() << " corpus models in " << rooms << " rooms, spots " << std::fixed
              << std::setprecision(1) << spot << " units apart; wrote " << opt.out << " (" << bytes << " bytes)\n";
    for (std::size_t k = 0; k < pieces.size(); ++k) std::cout << "  " << pieces[k].name << ": " << uses[k] << " placements\n";
    return 0;
}
