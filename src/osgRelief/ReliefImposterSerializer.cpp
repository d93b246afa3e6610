// .osgt / .osgb serialization of ReliefImposter, registered with libosgRelief. The views' drawables
// are not written: the asset is (as base64 of its .relief encoding), and they are rebuilt from
// it on reading, so the wrapper lists osg::Node, not osg::Group, among its associates.
#include <osgRelief/ReliefImposter>

#include <osg/Notify>
#include <osgDB/InputStream>
#include <osgDB/ObjectWrapper>
#include <osgDB/OutputStream>
#include <osgDB/Registry>

namespace {

const char* kBase64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string toBase64(const std::vector<std::uint8_t>& d)
{
    std::string out;
    out.reserve((d.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < d.size(); i += 3)
    {
        const std::uint32_t v = std::uint32_t(d[i]) << 16 | (i + 1 < d.size() ? std::uint32_t(d[i + 1]) << 8 : 0u) |
                                (i + 2 < d.size() ? std::uint32_t(d[i + 2]) : 0u);
        out += kBase64[v >> 18 & 63];
        out += kBase64[v >> 12 & 63];
        out += i + 1 < d.size() ? kBase64[v >> 6 & 63] : '=';
        out += i + 2 < d.size() ? kBase64[v & 63] : '=';
    }
    return out;
}

bool fromBase64(const std::string& s, std::vector<std::uint8_t>& out)
{
    int map[256];
    for (int& m : map) m = -1;
    for (int k = 0; k < 64; ++k) map[static_cast<unsigned char>(kBase64[k])] = k;
    out.clear();
    std::uint32_t acc = 0;
    int bits = 0;
    for (char c : s)
    {
        if (c == '=') break;
        const int v = map[static_cast<unsigned char>(c)];
        if (v < 0) return false;
        acc = acc << 6 | std::uint32_t(v);
        bits += 6;
        if (bits >= 8)
        {
            bits -= 8;
            out.push_back(std::uint8_t(acc >> bits));
        }
    }
    return true;
}

bool checkAsset(const osgRelief::ReliefImposter& node) { return node.getAsset() != nullptr; }

bool writeAsset(osgDB::OutputStream& os, const osgRelief::ReliefImposter& node)
{
    const std::string bad = osgRelief::validateReliefAsset(*node.getAsset());
    if (!bad.empty())
    {
        OSG_WARN << "osgRelief::ReliefImposter serializer: Asset of '" << node.getName() << "': " << bad << "; not written" << std::endl;
        return false;
    }
    os.writeWrappedString(toBase64(osgRelief::encodeReliefAsset(*node.getAsset())));
    os << std::endl;
    return true;
}

bool readAsset(osgDB::InputStream& is, osgRelief::ReliefImposter& node)
{
    std::string text;
    is.readWrappedString(text);
    std::vector<std::uint8_t> bytes;
    osgRelief::ReliefAsset asset;
    std::string error;
    if (!fromBase64(text, bytes))
    {
        OSG_WARN << "osgRelief::ReliefImposter serializer: Asset: not base64" << std::endl;
        return false;
    }
    if (!osgRelief::parseReliefAsset(bytes.data(), bytes.size(), "ReliefImposter Asset", asset, error) || !node.setAsset(asset, error))
    {
        OSG_WARN << "osgRelief::ReliefImposter serializer: " << error << std::endl;
        return false;
    }
    return true;
}

bool checkMethod(const osgRelief::ReliefImposter&) { return true; }

bool writeMethod(osgDB::OutputStream& os, const osgRelief::ReliefImposter& node)
{
    os << std::string(osgRelief::methodName(node.getMethod())) << std::endl;
    return true;
}

bool readMethod(osgDB::InputStream& is, osgRelief::ReliefImposter& node)
{
    std::string name;
    is >> name;
    osgRelief::Method m;
    if (!osgRelief::parseMethod(name, m))
    {
        OSG_WARN << "osgRelief::ReliefImposter serializer: Method: unknown method '" << name << "'" << std::endl;
        return false;
    }
    node.setMethod(m);
    return true;
}

}

REGISTER_OBJECT_WRAPPER(osgRelief_ReliefImposter, new osgRelief::ReliefImposter, osgRelief::ReliefImposter,
                        "osg::Object osg::Node osgRelief::ReliefImposter")
{
    ADD_USER_SERIALIZER(Method);
    ADD_BOOL_SERIALIZER(ExactDepth, false);
    ADD_BOOL_SERIALIZER(ClampZeroRadius, false);
    ADD_BOOL_SERIALIZER(SelfShadow, false);
    ADD_FLOAT_SERIALIZER(CrossFade, 1.0f);
    ADD_USER_SERIALIZER(Asset);
}
