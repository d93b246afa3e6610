// osgdb_relief: .relief assets as ReliefLOD nodes (read), relief assets back to .relief files
// (write), and baking on the fly: reading "model.glb.relief" when only model.glb exists (or when
// model.glb is newer) bakes it, and writing any other node to a .relief bakes it (osgconv
// model.glb model.relief). The format, the baker and all validation live in libosgRelief.
#include "../common/PluginOptions.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>

#include <osg/PagedLOD>
#include <osg/ValueObject>
#include <osgDB/FileNameUtils>
#include <osgDB/FileUtils>
#include <osgDB/ReadFile>
#include <osgDB/Registry>

#include <cfloat>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;

namespace {

using osgReliefPlugins::option;

// A number option: true when absent (value untouched) or valid; else `error` names it.
bool numberOption(const osgDB::Options* options, const std::string& key, double& value, std::string& error)
{
    return osgReliefPlugins::numberOption(options, key, -HUGE_VAL, HUGE_VAL, value, error);
}

bool bakeOptions(const osgDB::Options* options, osgRelief::BakeOptions& bake, std::string& error)
{
    const std::string layout = option(options, "layout");
    if (!layout.empty() && (!osgRelief::parseBakeLayout(layout, bake.layout) || bake.layout == osgRelief::BakeLayout::Frustum))
    {
        error = "option layout=" + layout + " is not one of auto, hull, faces, box, cube6, box6" +
            (layout == "frustum" ? " (a frustum needs its 14 numbers: use osgreliefbake --layout frustum --frustum F)" : "");
        return false;
    }
    double depth = bake.depthResolution, color = bake.colorResolution;
    if (!numberOption(options, "depthRes", depth, error) || !numberOption(options, "colorRes", color, error) ||
        !numberOption(options, "epsilon", bake.epsilon, error))
        return false;
    bake.depthResolution = int(depth);
    bake.colorResolution = int(color);
    return true;
}

// Whether a cached bake (model.<ext>.relief) was made with the bake options asked for now: each
// option given must match what the asset holds; those not given match any bake. `why` says
// what differs.
bool bakeMatches(const osgRelief::ReliefAsset& asset, const osgDB::Options* options, std::string& why)
{
    if (asset.views.empty()) return false;
    osgRelief::BakeOptions asked;
    std::string ignored;
    if (!bakeOptions(options, asked, ignored)) return true; // the bake would fail anyway; the read says why
    const osgRelief::ReliefView& v = asset.views[0];
    const int depth = asked.depthResolutionUsed();
    if (!option(options, "depthRes").empty() && v.heights.width() != depth)
        why = "depthRes=" + std::to_string(depth) + ", cached " + std::to_string(v.heights.width());
    else if (!option(options, "colorRes").empty() && v.colorWidth != asked.colorResolution)
        why = "colorRes=" + std::to_string(asked.colorResolution) + ", cached " + std::to_string(v.colorWidth);
    else if (!option(options, "epsilon").empty() && !v.radius.empty() && v.radiusEpsilon != asked.epsilon)
        why = "epsilon=" + option(options, "epsilon") + ", cached " + std::to_string(v.radiusEpsilon);
    else if (!option(options, "layout").empty() && asked.layout != osgRelief::BakeLayout::Auto)
    {
        const bool hull = asset.combine == osgRelief::ReliefAsset::Combine::Intersection;
        const bool faces = asset.combine == osgRelief::ReliefAsset::Combine::Partition;
        const bool wanted = asked.layout == osgRelief::BakeLayout::Hull ? hull
            : asked.layout == osgRelief::BakeLayout::Faces              ? faces
            : asked.layout == osgRelief::BakeLayout::Box                ? !hull && !faces && asset.views.size() == 1
                                                                        : !hull && !faces && asset.views.size() == 6;
        if (!wanted)
            why = "layout=" + option(options, "layout") + ", cached " +
                (hull        ? std::string("hull")
                     : faces ? std::string("faces")
                             : std::to_string(asset.views.size()) + " view(s)");
    }
    return why.empty();
}

// Options osgdb_relief does not know: one warning per option string, naming the known ones (a
// misspelt "depthres=64" would otherwise be ignored without a word).
void warnUnknownOptions(const osgDB::Options* options, const osgDB::ReaderWriter::FormatDescriptionMap& known)
{
    const auto unknown = osgReliefPlugins::unknownOptions(options, known);
    if (unknown.empty()) return;
    static std::mutex mutex;
    static std::set<std::string> warned;
    std::lock_guard<std::mutex> lock(mutex);
    if (!warned.insert(options->getOptionString()).second) return;
    std::string names;
    for (const auto& k : known) names += (names.empty() ? "" : ", ") + osgReliefPlugins::optionName(k.first);
    for (const auto& u : unknown)
        OSG_WARN << "osgdb_relief: option '" << u.first << "' is not one of osgdb_relief's; it ignores it" << u.second << " (its options: " << names
                 << ")" << std::endl;
}

// The baked asset of a node, on a headless context, with progress on OSG's notice stream.
bool bake(osg::Node* node, const std::string& name, const osgDB::Options* options, osgRelief::ReliefAsset& asset, std::string& error)
{
    osgRelief::BakeOptions bake;
    if (!bakeOptions(options, bake, error)) return false;
    osg::ref_ptr<osgRelief::HeadlessContext> context = osgRelief::HeadlessContext::create(error);
    if (!context)
    {
        error = "cannot bake without a GL context: " + error;
        return false;
    }
    int reported = -1;
    bake.progress = [&](const std::string& stage, double done) {
        const int percent = int(done * 100.0);
        if (percent / 10 == reported / 10) return;
        reported = percent;
        OSG_NOTICE << "osgdb_relief: baking " << name << ": " << percent << "% (" << stage << ")" << std::endl;
    };
    const auto start = std::chrono::steady_clock::now();
    osgRelief::BakeReport report;
    if (!osgRelief::ReliefBaker(context.get()).bake(node, bake, asset, report, error)) return false;
    OSG_NOTICE << "osgdb_relief: baked " << name << " in "
               << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() << " s, " << asset.views.size()
               << " view(s), " << (asset.views.empty() ? 0 : asset.views[0].heights.width()) << "^2 heights" << std::endl;
    return true;
}

// Where a file of `node` came from, as our glTF reader records it ("" when unknown).
std::string sourceOf(const osg::Node& node)
{
    std::string source;
    node.getUserValue("osgRelief.source", source);
    return source;
}

}

class ReaderWriterRelief : public osgDB::ReaderWriter
{
public:
    ReaderWriterRelief()
    {
        supportsExtension("relief", "osgRelief relief-texture asset (also model.<ext>.relief: bake model.<ext> on load)");
        supportsOption("method=<binary|exact|robust|analytic|maxmip>", "intersection method of the imposter (default maxmip)");
        supportsOption("clampZeroRadius", "robust: clamp zero safety radii to one texel instead of crossing them exactly");
        supportsOption("imposterOnly", "read: the bare ReliefImposter, without a ReliefLOD and its mesh");
        supportsOption("threshold=<pixels>", "read: ReliefLOD switch diameter in pixels (default 200)");
        supportsOption("pixelError=<pixels>", "read: switch where the baked geometric error projects to this many pixels");
        supportsOption("hysteresis=<0..1>", "read: ReliefLOD hysteresis band (default 0.1)");
        supportsOption("crossFade=<0..1>", "read: ReliefLOD dithered cross-fade band (default 0, off)");
        supportsOption("layout=<auto|hull|box|cube6|box6>", "bake: view layout (default auto: the better of hull and box)");
        supportsOption("depthRes=<N>", "bake: height texels per side (default: sized for a 200 px switch, 512)");
        supportsOption("colorRes=<N>", "bake: colour texels per side (default 256; 0: no colour)");
        supportsOption("epsilon=<0..1>", "bake: safety-radius error allowance (default 0)");
        supportsOption(
            "cache",
            "bake on load: write model.<ext>.relief next to the model, re-baked when the model is newer or the bake options differ");
        supportsOption("quantize8", "write: heights and normals in 8 bits");
    }

    const char* className() const override { return "osgRelief .relief reader/writer"; }

    // osgconv and others ask for objects: a .relief is a node.
    ReadResult readObject(const std::string& file, const Options* options) const override { return readNode(file, options); }

    WriteResult writeObject(const osg::Object& object, const std::string& file, const Options* options) const override
    {
        const osg::Node* node = dynamic_cast<const osg::Node*>(&object);
        return node ? writeNode(*node, file, options) : WriteResult(file + ": only a node can be written as .relief");
    }

    ReadResult readNode(const std::string& file, const Options* options) const override
    {
        if (!acceptsExtension(osgDB::getLowerCaseFileExtension(file))) return ReadResult::FILE_NOT_HANDLED;
        warnUnknownOptions(options, supportedOptions());
        std::string path = osgDB::findDataFile(file, options);
        osgRelief::ReliefAsset asset;
        std::string error;

        // model.glb.relief: bake model.glb unless a bake at least as new as it is there, made
        // with the bake options asked for now.
        const std::string model = osgDB::getNameLessExtension(file);
        const std::string modelPath = osgDB::getFileExtension(model).empty() ? std::string() : osgDB::findDataFile(model, options);
        std::error_code ec;
        bool stale = !modelPath.empty() && (path.empty() || fs::last_write_time(path, ec) < fs::last_write_time(modelPath, ec));
        const bool bakeOptionGiven = !option(options, "depthRes").empty() || !option(options, "colorRes").empty() ||
            !option(options, "epsilon").empty() || !option(options, "layout").empty();
        bool haveAsset = false; // the cached asset, read once: to compare, then to draw
        if (!modelPath.empty() && !stale && bakeOptionGiven)
        {
            std::string why, ignored;
            if (osgRelief::readReliefAsset(path, asset, ignored))
            {
                haveAsset = bakeMatches(asset, options, why);
                if (!haveAsset)
                {
                    OSG_NOTICE << "osgdb_relief: " << path << " was baked with other options (" << why << "); baking again" << std::endl;
                    stale = true;
                }
            }
        }
        if (stale)
        {
            const bool cache = !option(options, "cache").empty();
            std::string unwritable;
            if (cache && !osgRelief::checkReliefAssetTarget(modelPath + ".relief", unwritable))
                OSG_WARN << "osgdb_relief: the bake will not be cached: " << unwritable << std::endl;
            osg::ref_ptr<osg::Node> mesh = osgDB::readRefNodeFile(modelPath, options);
            if (!mesh) return ReadResult(modelPath + ": cannot be read, so it cannot be baked");
            if (!bake(mesh.get(), osgDB::getSimpleFileName(modelPath), options, asset, error)) return ReadResult(modelPath + ": " + error);
            asset.source = osgDB::getSimpleFileName(modelPath);
            path = modelPath + ".relief";
            if (cache && unwritable.empty())
            {
                osgRelief::ReliefWriteOptions w;
                w.quantize8 = !option(options, "quantize8").empty();
                if (!osgRelief::writeReliefAsset(asset, path, w, error))
                {
                    OSG_WARN << "osgdb_relief: not cached: " << error << std::endl;
                }
                else
                {
                    OSG_NOTICE << "osgdb_relief: cached the bake in " << path << std::endl;
                }
            }
            osg::ref_ptr<osg::Node> node = makeNode(asset, path, options, mesh.get(), error);
            return node ? ReadResult(node.get()) : ReadResult(error);
        }
        if (path.empty()) return ReadResult::FILE_NOT_FOUND;
        osg::ref_ptr<osg::Node> node;
        if (haveAsset) node = makeNode(asset, path, options, nullptr, error);
        else if (!osgRelief::readReliefAsset(path, asset, error))
        {
            // Damaged views (a truncated copy, a flipped bit): the header may still name the mesh.
            std::string ignored;
            if (osgRelief::readReliefAssetHeader(path, asset, ignored)) node = meshInstead(asset, path, options, error);
        }
        else node = makeNode(asset, path, options, nullptr, error);
        return node ? ReadResult(node.get()) : ReadResult(error);
    }

    WriteResult writeNode(const osg::Node& node, const std::string& file, const Options* options) const override
    {
        if (!acceptsExtension(osgDB::getLowerCaseFileExtension(file))) return WriteResult::FILE_NOT_HANDLED;
        warnUnknownOptions(options, supportedOptions());
        {
            // Before any bake: a target that cannot be written is refused now.
            std::string error;
            if (!osgRelief::checkReliefAssetTarget(file, error)) return WriteResult(error);
        }
        const osgRelief::ReliefImposter* imposter = dynamic_cast<const osgRelief::ReliefImposter*>(&node);
        if (const osgRelief::ReliefLOD* lod = dynamic_cast<const osgRelief::ReliefLOD*>(&node))
            imposter = lod->getNumChildren() > 1 ? dynamic_cast<const osgRelief::ReliefImposter*>(lod->getChild(1)) : nullptr;
        osgRelief::ReliefWriteOptions w;
        w.quantize8 = !option(options, "quantize8").empty();
        std::string error;
        if (imposter)
        {
            if (!imposter->getAsset()) return WriteResult(file + ": the ReliefImposter holds no asset");
            if (!osgRelief::writeReliefAsset(*imposter->getAsset(), file, w, error)) return WriteResult(error);
            return WriteResult::FILE_SAVED;
        }
        // Any other node: bake it. The copy keeps the caller's node untouched.
        osg::ref_ptr<osg::Node> copy = static_cast<osg::Node*>(node.clone(osg::CopyOp::SHALLOW_COPY));
        osgRelief::ReliefAsset asset;
        if (!bake(copy.get(), node.getName().empty() ? file : node.getName(), options, asset, error))
            return WriteResult(file + ": " + error);
        const std::string source = sourceOf(node);
        if (source.empty())
        {
            OSG_WARN << "osgdb_relief: " << file << ": the mesh's file is not known (only osgRelief's glTF reader records "
                     << "it), so the asset names no source and reads back as a bare imposter" << std::endl;
        }
        else
        {
            const fs::path rel = fs::path(source).lexically_proximate(fs::absolute(file).parent_path());
            asset.source = rel.generic_string();
        }
        if (!osgRelief::writeReliefAsset(asset, file, w, error)) return WriteResult(error);
        return WriteResult::FILE_SAVED;
    }

private:
    // A ReliefLOD of the imposter and the mesh (paged in from the asset's source), or the bare
    // imposter with imposterOnly or when the asset names no source. `mesh`, when given, is the
    // model just baked, used directly instead of paging it in again.
    osg::ref_ptr<osg::Node> makeNode(const osgRelief::ReliefAsset& asset, const std::string& path, const Options* options,
                                     osg::Node* mesh, std::string& error) const
    {
        osg::ref_ptr<osgRelief::ReliefImposter> imposter = new osgRelief::ReliefImposter;
        const std::string method = option(options, "method");
        if (!method.empty())
        {
            osgRelief::Method m;
            if (!osgRelief::parseMethod(method, m))
            {
                error = path + ": option method=" + method + " is not one of binary, exact, robust, analytic, maxmip";
                return nullptr;
            }
            imposter->setMethod(m);
        }
        imposter->setClampZeroRadius(!option(options, "clampZeroRadius").empty());
        if (!imposter->setAsset(asset, options, error))
        {
            error = path + ": " + error;
            return mesh ? nullptr : meshInstead(asset, path, options, error);
        }
        imposter->setName(osgDB::getSimpleFileName(path));
        if (!option(options, "imposterOnly").empty() || (asset.source.empty() && !mesh)) return imposter;
        if (!mesh)
        {
            // The mesh the asset names is not there (the asset copied elsewhere, the model
            // renamed): say so once, now, and draw the imposter at every size rather than have
            // the pager look for it every frame.
            const std::string meshPath = sourcePath(asset, path);
            std::error_code ec;
            if (!fs::is_regular_file(meshPath, ec) && osgDB::findDataFile(meshPath, options).empty())
            {
                OSG_WARN << "osgdb_relief: " << path << ": its mesh " << meshPath << " (\"" << asset.source
                         << "\" in the asset) is not there; drawing the imposter at every distance" << std::endl;
                return imposter;
            }
        }

        osg::ref_ptr<osgRelief::ReliefLOD> lod = new osgRelief::ReliefLOD;
        lod->setName(osgDB::getSimpleFileName(path));
        double threshold = lod->getThreshold(), hysteresis = lod->getHysteresis(), fade = 0.0, pixelError = 0.0;
        if (!numberOption(options, "threshold", threshold, error) || !numberOption(options, "hysteresis", hysteresis, error) ||
            !numberOption(options, "crossFade", fade, error) || !numberOption(options, "pixelError", pixelError, error))
        {
            error = path + ": " + error;
            return nullptr;
        }
        lod->setThreshold(threshold);
        lod->setHysteresis(hysteresis);
        lod->setCrossFadeBand(fade);
        if (pixelError != 0.0)
        {
            lod->setThresholdMode(osgRelief::ReliefLOD::ThresholdMode::GeometricError);
            lod->setMaxScreenSpaceError(pixelError);
        }
        // Paged: the DatabasePager loads the mesh the first time a camera wants it, and expires
        // it when none has for a while. Until then ReliefLOD draws the imposter.
        lod->addChild(mesh ? mesh : pagedMesh(sourcePath(asset, path), imposter->getBound(), options).get());
        lod->addChild(imposter.get());
        return lod;
    }

    // The asset at `path` cannot give an imposter (`error` says why): a ReliefLOD that draws its
    // mesh at every distance, with one warning, when the header names a mesh that is there.
    // Otherwise nullptr, and `error` says also why the mesh cannot stand in.
    osg::ref_ptr<osg::Node> meshInstead(const osgRelief::ReliefAsset& header, const std::string& path, const Options* options,
                                        std::string& error) const
    {
        if (!option(options, "imposterOnly").empty()) return nullptr;
        if (header.source.empty())
        {
            error += "; the asset names no mesh to draw instead";
            return nullptr;
        }
        const std::string meshPath = sourcePath(header, path);
        std::error_code ec;
        if (!fs::is_regular_file(meshPath, ec))
        {
            error += "; its mesh " + meshPath + " is not there to draw instead";
            return nullptr;
        }
        OSG_WARN << "osgdb_relief: " << error << "; drawing its mesh " << meshPath << " at every distance instead" << std::endl;
        const glm::dvec3 lo = header.boundsMin, hi = header.boundsMax;
        const osg::BoundingBox box(osg::Vec3(float(lo.x), float(lo.y), float(lo.z)), osg::Vec3(float(hi.x), float(hi.y), float(hi.z)));
        osg::ref_ptr<osgRelief::ReliefLOD> lod = new osgRelief::ReliefLOD;
        lod->setName(osgDB::getSimpleFileName(path));
        lod->addChild(pagedMesh(meshPath, osg::BoundingSphere(box), options).get());
        // An imposter without an asset: ReliefLOD draws the mesh in its place.
        osg::ref_ptr<osgRelief::ReliefImposter> empty = new osgRelief::ReliefImposter;
        empty->setName(osgDB::getSimpleFileName(path) + " (damaged)");
        lod->addChild(empty.get());
        return lod;
    }

    static std::string sourcePath(const osgRelief::ReliefAsset& asset, const std::string& path)
    {
        const fs::path source(asset.source);
        return source.is_absolute() ? asset.source : (fs::path(path).parent_path() / source).lexically_normal().string();
    }

    static osg::ref_ptr<osg::PagedLOD> pagedMesh(const std::string& file, const osg::BoundingSphere& bound, const Options* options)
    {
        osg::ref_ptr<osg::PagedLOD> paged = new osg::PagedLOD;
        paged->setFileName(0, file);
        paged->setRange(0, 0.0f, FLT_MAX);
        paged->setCenterMode(osg::LOD::USER_DEFINED_CENTER);
        paged->setCenter(bound.center());
        paged->setRadius(bound.radius());
        if (options) paged->setDatabaseOptions(const_cast<Options*>(options));
        return paged;
    }
};

REGISTER_OSGPLUGIN(relief, ReaderWriterRelief)
