// osgdb_relief: .relief assets as ReliefImposter nodes (read), and a ReliefImposter's asset back
// to a .relief file (write). The format and all validation live in libosgRelief.
#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefImposter>

#include <osgDB/FileNameUtils>
#include <osgDB/FileUtils>
#include <osgDB/Registry>

#include <sstream>

namespace {

// "method=robust quantize8" -> the value of one key ("" when absent, "1" for a bare flag).
std::string option(const osgDB::Options* options, const std::string& key)
{
    if (!options) return std::string();
    std::istringstream in(options->getOptionString());
    for (std::string token; in >> token;)
    {
        const std::size_t eq = token.find('=');
        if (token.substr(0, eq) == key) return eq == std::string::npos ? std::string("1") : token.substr(eq + 1);
    }
    return std::string();
}

}

class ReaderWriterRelief : public osgDB::ReaderWriter
{
public:
    ReaderWriterRelief()
    {
        supportsExtension("relief", "osgRelief relief-texture asset");
        supportsOption("method=<binary|exact|robust|analytic|maxmip>", "intersection method of the imposter (default maxmip)");
        supportsOption("clampZeroRadius", "robust: clamp zero safety radii to one texel instead of crossing them exactly");
        supportsOption("quantize8", "write: heights and normals in 8 bits");
    }

    const char* className() const override { return "osgRelief .relief reader/writer"; }

    // osgconv and others ask for objects: a .relief is a node.
    ReadResult readObject(const std::string& file, const Options* options) const override { return readNode(file, options); }

    WriteResult writeObject(const osg::Object& object, const std::string& file, const Options* options) const override
    {
        const osg::Node* node = dynamic_cast<const osg::Node*>(&object);
        return node ? writeNode(*node, file, options) : WriteResult(file + ": only a ReliefImposter can be written as .relief");
    }

    ReadResult readNode(const std::string& file, const Options* options) const override
    {
        if (!acceptsExtension(osgDB::getLowerCaseFileExtension(file))) return ReadResult::FILE_NOT_HANDLED;
        const std::string path = osgDB::findDataFile(file, options);
        if (path.empty()) return ReadResult::FILE_NOT_FOUND;
        osgRelief::ReliefAsset asset;
        std::string error;
        if (!osgRelief::readReliefAsset(path, asset, error)) return ReadResult(error);
        osg::ref_ptr<osgRelief::ReliefImposter> imposter = new osgRelief::ReliefImposter;
        const std::string method = option(options, "method");
        if (!method.empty())
        {
            osgRelief::Method m;
            if (!osgRelief::parseMethod(method, m))
                return ReadResult(path + ": option method=" + method + " is not one of binary, exact, robust, analytic, maxmip");
            imposter->setMethod(m);
        }
        imposter->setClampZeroRadius(!option(options, "clampZeroRadius").empty());
        if (!imposter->setAsset(asset, error)) return ReadResult(path + ": " + error);
        imposter->setName(osgDB::getSimpleFileName(path));
        return imposter.release();
    }

    WriteResult writeNode(const osg::Node& node, const std::string& file, const Options* options) const override
    {
        if (!acceptsExtension(osgDB::getLowerCaseFileExtension(file))) return WriteResult::FILE_NOT_HANDLED;
        const osgRelief::ReliefImposter* imposter = dynamic_cast<const osgRelief::ReliefImposter*>(&node);
        if (!imposter || !imposter->getAsset())
            return WriteResult(file + ": only a ReliefImposter with a baked asset can be written as .relief "
                                      "(bake a mesh with osgreliefbake)");
        osgRelief::ReliefWriteOptions w;
        w.quantize8 = !option(options, "quantize8").empty();
        std::string error;
        if (!osgRelief::writeReliefAsset(*imposter->getAsset(), file, error, w)) return WriteResult(error);
        return WriteResult::FILE_SAVED;
    }
};

REGISTER_OSGPLUGIN(relief, ReaderWriterRelief)
