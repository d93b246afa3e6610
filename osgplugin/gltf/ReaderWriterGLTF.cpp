// osgdb_gltf: glTF 2.0 (.gltf with embedded or external buffers, .glb) into an OSG graph, through
// tinygltf. Node hierarchy with matrices and TRS, all index types, triangles/strips/fans (and
// points and lines), normals (generated where absent), texcoords, vertex colours (quantized as
// KHR_mesh_quantization allows, sparse or not), and the material as fixed function can draw it:
// base colour factor and texture (with its sampler and KHR_texture_transform), emission, alpha
// modes (MASK as an alpha test, BLEND blended), double sidedness and KHR_materials_unlit
// (doc/design.md, "The glTF reader"). A malformed file gets one error naming the field and value.
#include <osg/AlphaFunc>
#include <osg/BlendFunc>
#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Image>
#include <osg/Material>
#include <osg/MatrixTransform>
#include <osg/Texture2D>
#include <osg/ValueObject>
#include <osgDB/FileNameUtils>
#include <osgDB/FileUtils>
#include <osgDB/Registry>
#include <osgUtil/SmoothingVisitor>

#include <tiny_gltf.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <sys/stat.h>

namespace {

// The files a glTF names (external buffers, images) are read through these instead of
// tinygltf's own: tinygltf takes a file's size from seeking to its end, and ext4 answers
// 2^63 - 1 for a directory, so a buffer whose uri is "." asked for 8 EiB and aborted the
// reader (fuzz/regressions/gltf/buffer-uri-is-a-directory.gltf). Only regular files of at
// most 4 GiB (glTF's own limit on a buffer) are read; nothing is ever written.
bool isRegularFile(const std::string& path, std::uint64_t* size = nullptr)
{
    struct stat st;
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
    if (size) *size = std::uint64_t(st.st_size);
    return true;
}

// The first of `texts` that the first 64 MiB of the regular file at `path` hold (a .glb's JSON
// chunk is at its start), or null.
const char* firstMentioned(const std::string& path, std::initializer_list<const char*> texts)
{
    std::uint64_t size = 0;
    if (!isRegularFile(path, &size)) return nullptr;
    std::ifstream in(path, std::ios::binary);
    std::string head(std::size_t(std::min<std::uint64_t>(size, std::uint64_t(64) << 20)), '\0');
    in.read(head.data(), std::streamsize(head.size()));
    head.resize(std::size_t(std::max<std::streamsize>(0, in.gcount())));
    for (const char* t : texts)
        if (head.find(t) != std::string::npos) return t;
    return nullptr;
}

bool readExternalFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void*)
{
    auto refuse = [&](const std::string& why) {
        if (err) *err += path + ": " + why + "\n";
        return false;
    };
    std::uint64_t size = 0;
    if (!isRegularFile(path, &size)) return refuse("not a regular file (a missing file, a directory or a device)");
    if (size == 0) return refuse("the file is empty");
    if (size > 0xffffffffull) return refuse("the file is " + std::to_string(size) + " bytes, more than glTF's 4 GiB");
    std::ifstream in(path, std::ios::binary);
    out->resize(std::size_t(size));
    if (!in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size)))
        return refuse("cannot be read (" + std::to_string(in.gcount()) + " of " + std::to_string(size) + " bytes)");
    return true;
}

// An image's size from its header, before anything is decoded: a header may claim any size,
// and the decoder allocates what it claims (found by fuzz_gltf: a 2x2 BMP whose header said
// 49153 x 4098 asked for 800 MB). PNG and JPEG (glTF's own formats), BMP, GIF, PSD and TGA;
// false for anything else, and for a header that is cut short.
bool imageSize(const unsigned char* d, std::size_t n, std::uint64_t& w, std::uint64_t& h, std::string& format)
{
    auto be16 = [&](std::size_t i) { return std::uint64_t(d[i]) << 8 | d[i + 1]; };
    auto be32 = [&](std::size_t i) { return be16(i) << 16 | be16(i + 2); };
    auto le16 = [&](std::size_t i) { return std::uint64_t(d[i + 1]) << 8 | d[i]; };
    auto le32 = [&](std::size_t i) { return le16(i + 2) << 16 | le16(i); };
    static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (n >= 24 && std::memcmp(d, png, 8) == 0)
    {
        format = "PNG";
        w = be32(16);
        h = be32(20);
        return true;
    }
    if (n >= 4 && d[0] == 0xff && d[1] == 0xd8)
    {
        format = "JPEG";
        for (std::size_t i = 2; i + 4 <= n;)
        {
            if (d[i] != 0xff) return false;
            const unsigned char m = d[i + 1];
            if (m == 0xff)
            {
                ++i; // fill byte
                continue;
            }
            if (m == 0x01 || (m >= 0xd0 && m <= 0xd8)) // no length
            {
                i += 2;
                continue;
            }
            if (m >= 0xc0 && m <= 0xcf && m != 0xc4 && m != 0xc8 && m != 0xcc) // a start of frame
            {
                if (i + 9 > n) return false;
                h = be16(i + 5);
                w = be16(i + 7);
                return true;
            }
            i += 2 + std::size_t(be16(i + 2));
        }
        return false;
    }
    if (n >= 26 && d[0] == 'B' && d[1] == 'M')
    {
        format = "BMP";
        if (le32(14) == 12)
        {
            w = le16(18);
            h = le16(20);
            return true;
        }
        const std::int32_t sw = std::int32_t(std::uint32_t(le32(18))), sh = std::int32_t(std::uint32_t(le32(22)));
        w = std::uint64_t(sw < 0 ? -std::int64_t(sw) : sw);
        h = std::uint64_t(sh < 0 ? -std::int64_t(sh) : sh);
        return true;
    }
    if (n >= 10 && std::memcmp(d, "GIF8", 4) == 0)
    {
        format = "GIF";
        w = le16(6);
        h = le16(8);
        return true;
    }
    if (n >= 22 && std::memcmp(d, "8BPS", 4) == 0)
    {
        format = "PSD";
        h = be32(14);
        w = be32(18);
        return true;
    }
    // Formats whose headers this does not read (PNM, Radiance HDR, Softimage PIC): refused.
    if (n >= 2 && ((d[0] == 'P' && d[1] >= '1' && d[1] <= '7') || (d[0] == '#' && d[1] == '?'))) return false;
    if (n >= 4 && d[0] == 0x53 && d[1] == 0x80 && d[2] == 0xf6 && d[3] == 0x34) return false;
    if (n >= 18) // TGA has no magic: its header's size, which is what its decoder reads
    {
        format = "TGA";
        w = le16(12);
        h = le16(14);
        return true;
    }
    return false;
}

// The texels this reader decodes: per image and per file (tinygltf's image callback).
struct ImageBudget
{
    std::uint64_t perImage, perFile, used = 0;
    const tinygltf::Model* model = nullptr; ///< the model being read: its buffers hold images given by buffer view
};

bool loadImage(tinygltf::Image* image, const int index, std::string* err, std::string* warn, int reqWidth, int reqHeight,
               const unsigned char* bytes, int size, void* user)
{
    auto* budget = static_cast<ImageBudget*>(user);
    std::uint64_t w = 0, h = 0;
    std::string format;
    // An image this reader will not decode is left empty, with a warning, and the model is
    // read without it (its materials drawn untextured), as a viewer would rather than refuse
    // the whole file for one texture (a WebP or KTX2 one, a damaged one).
    auto refuse = [&](const std::string& why) {
        if (warn) *warn += "image " + std::to_string(index) + ": " + why + "; drawn without it\n";
        return true;
    };
    // An image in a buffer view: this tinygltf passes the view's range without checking that it
    // lies in its buffer (found by fuzz_gltf: a read past a 188-byte buffer).
    if (image && image->bufferView >= 0 && budget->model)
    {
        const tinygltf::Model& m = *budget->model;
        const tinygltf::BufferView& bv = m.bufferViews[std::size_t(image->bufferView)]; // tinygltf checked the index
        const std::size_t have = m.buffers[std::size_t(bv.buffer)].data.size(); // and this one
        if (bv.byteOffset > have || bv.byteLength > have - bv.byteOffset)
            return refuse("its buffer view " + std::to_string(image->bufferView) + " (" + std::to_string(bv.byteLength) +
                          " bytes at offset " + std::to_string(bv.byteOffset) + ") runs past its buffer (" + std::to_string(have) +
                          " bytes)");
    }
    if (!bytes || size <= 0 || !imageSize(bytes, std::size_t(size), w, h, format))
        return refuse("not a PNG or JPEG image (nor BMP, GIF, PSD or TGA) whose header gives its size");
    if (w == 0 || h == 0 || w > 32768 || h > 32768 || w * h > budget->perImage)
        return refuse(format + " of " + std::to_string(w) + " x " + std::to_string(h) + " texels, more than this reader decodes (" +
                      std::to_string(budget->perImage) + " texels, 32768 a side)");
    if (budget->used + w * h > budget->perFile)
        return refuse(format + " of " + std::to_string(w) + " x " + std::to_string(h) + " texels after " + std::to_string(budget->used) +
                      " in the file's other images, more than this reader decodes for one file (" + std::to_string(budget->perFile) + ")");
    budget->used += w * h;
    // tinygltf's own decoder, as it would be called without this check (RGBA, as before).
    std::string decodeError;
    if (!tinygltf::LoadImageData(image, index, &decodeError, warn, reqWidth, reqHeight, bytes, size, nullptr))
    {
        image->image.clear();
        return refuse(format + " that cannot be decoded (" + decodeError.substr(0, decodeError.find('\n')) + ")");
    }
    (void)err;
    return true;
}

tinygltf::TinyGLTF makeLoader(ImageBudget& images)
{
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(loadImage, &images);
    tinygltf::FsCallbacks fs{};
    fs.FileExists = [](const std::string& path, void*) { return isRegularFile(path); };
    fs.ExpandFilePath = [](const std::string& path, void*) { return path; };
    fs.ReadWholeFile = readExternalFile;
    fs.WriteWholeFile = [](std::string* err, const std::string& path, const std::vector<unsigned char>&, void*) {
        if (err) *err += path + ": osgdb_gltf does not write files\n";
        return false;
    };
    fs.user_data = nullptr;
    loader.SetFsCallbacks(fs);
    return loader;
}

// The glb container (header, then 8-byte chunk headers and their payloads), checked before
// tinygltf sees it: this tinygltf copies the BIN chunk without checking that it fits in the
// file (fuzz/regressions/gltf/bin-chunk-past-the-end.glb).
bool checkGlb(const unsigned char* data, std::size_t size, std::string& error)
{
    auto u32 = [&](std::size_t at) {
        return std::uint32_t(data[at]) | std::uint32_t(data[at + 1]) << 8 | std::uint32_t(data[at + 2]) << 16 | std::uint32_t(data[at + 3]) << 24;
    };
    std::ostringstream e;
    if (size < 12)
        e << "glb header: the file is " << size << " bytes, too short for the 12-byte header";
    else if (std::memcmp(data, "glTF", 4) != 0)
        e << "glb header: the magic is not \"glTF\"";
    else if (u32(4) != 2)
        e << "glb header: version " << u32(4) << ", expected 2";
    else if (u32(8) > size)
        e << "glb header: length " << u32(8) << " is more than the file's " << size << " bytes";
    else
    {
        const std::size_t end = u32(8);
        std::size_t at = 12;
        for (int chunk = 0; at < end && e.str().empty(); ++chunk)
        {
            if (end - at < 8)
            {
                e << "glb chunk " << chunk << " at offset " << at << ": " << (end - at) << " bytes left, too few for a chunk header";
                break;
            }
            const std::uint32_t length = u32(at), type = u32(at + 4);
            if (length > end - at - 8)
                e << "glb chunk " << chunk << " at offset " << at << ": length " << length << " runs past the end of the data ("
                  << end << " bytes): the file is truncated";
            else if (chunk == 0 && type != 0x4E4F534Au)
                e << "glb chunk 0: type 0x" << std::hex << type << ", expected JSON (0x4e4f534a)";
            at += 8 + std::size_t(length);
        }
        if (e.str().empty() && end < 20) e << "glb: no JSON chunk";
    }
    error = e.str();
    return error.empty();
}

// What a file's images may decode to: a 16384^2 image, 2^30 texels (4 GiB as RGBA) in all.
ImageBudget fileImageBudget() { return ImageBudget{std::uint64_t(1) << 28, std::uint64_t(1) << 30}; }

// glb (its container checked first) or JSON from bytes in memory; external files relative to
// baseDir; images within `images`.
bool loadModel(const unsigned char* data, std::size_t size, bool glb, const std::string& baseDir, tinygltf::Model& model, std::string& warn,
               std::string& error, ImageBudget images)
{
    if (glb && !checkGlb(data, size, error)) return false;
    if (size > 0xffffffffu)
    {
        error = "larger than 4 GiB";
        return false;
    }
    images.model = &model;
    tinygltf::TinyGLTF loader = makeLoader(images);
    return glb ? loader.LoadBinaryFromMemory(&model, &error, &warn, data, static_cast<unsigned int>(size), baseDir)
               : loader.LoadASCIIFromString(&model, &error, &warn, reinterpret_cast<const char*>(data), static_cast<unsigned int>(size),
                                            baseDir);
}

struct Failure
{
    std::string what;
};

[[noreturn]] void fail(const std::string& what) { throw Failure{what}; }

std::string str(std::size_t v) { return std::to_string(v); }

const char* componentName(int c)
{
    switch (c)
    {
        case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
        case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
        case TINYGLTF_COMPONENT_TYPE_INT: return "INT";
        case TINYGLTF_COMPONENT_TYPE_DOUBLE: return "DOUBLE";
        default: return "unknown";
    }
}

class Converter
{
public:
    /** `file` names the source in warnings. */
    explicit Converter(const tinygltf::Model& m, const std::string& file = "glTF") : _m(m), _file(file) {}

    osg::ref_ptr<osg::Node> scene()
    {
        if (_m.scenes.empty()) fail("no scene: the file defines no scenes");
        const int s = _m.defaultScene >= 0 ? _m.defaultScene : 0;
        if (s >= int(_m.scenes.size())) fail("scene: default scene " + str(s) + " does not exist (" + str(_m.scenes.size()) + " scenes)");
        osg::ref_ptr<osg::Group> root = new osg::Group;
        root->setName(_m.scenes[s].name);
        for (int n : _m.scenes[s].nodes) root->addChild(node(n, 0).get());
        return root;
    }

private:
    const tinygltf::Model& _m;
    const std::string _file;
    std::set<int> _path;
    std::map<int, osg::ref_ptr<osg::Texture2D>> _textures;
    std::set<int> _unusable; ///< images already warned of

    // KHR_texture_transform of a textureInfo: u' = R(rotation) S(scale) u + offset, the rotation
    // turning the coordinates counter-clockwise as the extension's text and examples say
    // (u' = cos u + sin v, v' = -sin u + cos v before the offset); identity where absent.
    struct UvTransform
    {
        double ox = 0.0, oy = 0.0, rotation = 0.0, sx = 1.0, sy = 1.0;
        int texCoord = -1; ///< the set it names instead of the textureInfo's, or -1
        osg::Vec2 apply(float u, float v) const
        {
            const double su = sx * u, sv = sy * v, c = std::cos(rotation), s = std::sin(rotation);
            return osg::Vec2(float(c * su + s * sv + ox), float(-s * su + c * sv + oy));
        }
    };

    // A material's base colour (baseColor()).
    struct BaseColor
    {
        osg::Vec4 factor{1, 1, 1, 1};
        int texture = -1, texCoord = 0;
        UvTransform transform;
    };

    osg::ref_ptr<osg::Node> node(int index, int depth)
    {
        if (index < 0 || index >= int(_m.nodes.size())) fail("node " + std::to_string(index) + ": does not exist (" + str(_m.nodes.size()) + " nodes)");
        if (_path.count(index) || depth > 1000) fail("node " + std::to_string(index) + ": the node hierarchy has a cycle");
        _path.insert(index);
        const tinygltf::Node& n = _m.nodes[index];
        osg::ref_ptr<osg::MatrixTransform> xf = new osg::MatrixTransform;
        xf->setName(n.name);
        xf->setMatrix(localMatrix(n, index));
        if (n.mesh >= 0) xf->addChild(mesh(n.mesh).get());
        for (int c : n.children) xf->addChild(node(c, depth + 1).get());
        _path.erase(index);
        return xf;
    }

    osg::Matrixd localMatrix(const tinygltf::Node& n, int index)
    {
        auto finite = [&](const std::vector<double>& v, const char* field) {
            for (double x : v)
                if (!std::isfinite(x)) fail("node " + std::to_string(index) + " " + field + ": has a value that is not finite");
        };
        if (!n.matrix.empty())
        {
            if (n.matrix.size() != 16) fail("node " + std::to_string(index) + " matrix: has " + str(n.matrix.size()) + " values, expected 16");
            finite(n.matrix, "matrix");
            // glTF is column-major for column vectors: the same memory layout as OSG's.
            return osg::Matrixd(n.matrix.data());
        }
        osg::Matrixd m;
        if (!n.scale.empty())
        {
            if (n.scale.size() != 3) fail("node " + std::to_string(index) + " scale: has " + str(n.scale.size()) + " values, expected 3");
            finite(n.scale, "scale");
            m = osg::Matrixd::scale(n.scale[0], n.scale[1], n.scale[2]);
        }
        if (!n.rotation.empty())
        {
            if (n.rotation.size() != 4) fail("node " + std::to_string(index) + " rotation: has " + str(n.rotation.size()) + " values, expected 4");
            finite(n.rotation, "rotation");
            m = m * osg::Matrixd::rotate(osg::Quat(n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]));
        }
        if (!n.translation.empty())
        {
            if (n.translation.size() != 3) fail("node " + std::to_string(index) + " translation: has " + str(n.translation.size()) + " values, expected 3");
            finite(n.translation, "translation");
            m = m * osg::Matrixd::translate(n.translation[0], n.translation[1], n.translation[2]);
        }
        return m; // OSG's row-vector convention: scale, then rotate, then translate (T R S)
    }

    // Reads accessor `a` as `components` floats per element (a VEC3 read as four gets alpha 1):
    // FLOAT as it is; the integer types (colours and texture coordinates in core glTF, and
    // positions, normals and coordinates under KHR_mesh_quantization) mapped to [0, 1] or
    // [-1, 1] where the accessor is normalized, else taken as they are; a sparse accessor's
    // substitutions applied over its values (zeros where it has no buffer view). `field` names
    // it in errors.
    std::vector<float> floats(int a, int components, const std::string& field)
    {
        const tinygltf::Accessor& acc = accessor(a, field, true);
        const int have = tinygltf::GetNumComponentsInType(std::uint32_t(acc.type));
        if (have != components && !(components == 4 && have == 3))
            fail(field + ": accessor " + std::to_string(a) + " has " + std::to_string(have) + " components per element, expected " + std::to_string(components));
        const int size = tinygltf::GetComponentSizeInBytes(std::uint32_t(acc.componentType));
        const int t = acc.componentType;
        if (t != TINYGLTF_COMPONENT_TYPE_FLOAT && t != TINYGLTF_COMPONENT_TYPE_BYTE && t != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
            t != TINYGLTF_COMPONENT_TYPE_SHORT && t != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)
            fail(field + ": accessor " + std::to_string(a) + " has component type " + componentName(acc.componentType) +
                 ", expected FLOAT, BYTE, UNSIGNED_BYTE, SHORT or UNSIGNED_SHORT");
        const bool norm = acc.normalized;
        auto decode = [&](const std::uint8_t* p) {
            switch (acc.componentType)
            {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: {
                float v;
                std::memcpy(&v, p, 4);
                return v;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return norm ? p[0] / 255.0f : float(p[0]);
            case TINYGLTF_COMPONENT_TYPE_BYTE: {
                const auto b = std::int8_t(p[0]);
                return norm ? std::max(-1.0f, b / 127.0f) : float(b);
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                std::uint16_t v;
                std::memcpy(&v, p, 2);
                return norm ? v / 65535.0f : float(v);
            }
            default: {
                std::int16_t v;
                std::memcpy(&v, p, 2);
                return norm ? std::max(-1.0f, v / 32767.0f) : float(v);
            }
            }
        };
        std::vector<float> out;
        if (acc.bufferView >= 0 || !acc.sparse.isSparse)
        {
            // The byte range is checked before anything is allocated: a count the buffer cannot
            // hold is refused by name, not attempted.
            const std::uint8_t* base;
            std::size_t stride;
            bytesOf(acc, a, field, base, stride);
            out.assign(acc.count * std::size_t(components), 1.0f);
            for (std::size_t e = 0; e < acc.count; ++e)
                for (int c = 0; c < have; ++c) out[e * components + c] = decode(base + e * stride + std::size_t(c) * size);
        }
        else
        {
            // Zeros under the substitutions: as many as the substitutions could reach, at most.
            if (acc.count > (std::size_t(1) << 26))
                fail(field + ": accessor " + std::to_string(a) + " is sparse over " + str(acc.count) +
                     " elements without a buffer view, more than this reader takes (2^26)");
            out.assign(acc.count * std::size_t(components), 1.0f);
            for (std::size_t e = 0; e < acc.count; ++e)
                for (int c = 0; c < have; ++c) out[e * components + c] = 0.0f;
        }
        if (acc.sparse.isSparse)
        {
            const std::string where = field + ": accessor " + std::to_string(a) + " sparse";
            const auto& sp = acc.sparse;
            if (sp.count < 1 || std::size_t(sp.count) > acc.count)
                fail(where + " count: " + std::to_string(sp.count) + ", expected 1 to the accessor's " + str(acc.count));
            const int indexSize = sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ? 1
                : sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT                ? 2
                : sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT                  ? 4
                                                                                                    : 0;
            if (!indexSize)
                fail(where + " indices: component type " + componentName(sp.indices.componentType) +
                     ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
            const std::size_t n = std::size_t(sp.count), element = std::size_t(size) * std::size_t(have);
            const std::uint8_t* idx =
                viewBytes(sp.indices.bufferView, sp.indices.byteOffset, n * std::size_t(indexSize), where + " indices");
            const std::uint8_t* val = viewBytes(sp.values.bufferView, sp.values.byteOffset, n * element, where + " values");
            for (std::size_t k = 0; k < n; ++k)
            {
                std::uint32_t i = 0;
                std::memcpy(&i, idx + k * std::size_t(indexSize), std::size_t(indexSize)); // little-endian, as glTF
                if (i >= acc.count)
                    fail(where + " indices: index " + std::to_string(i) + " at position " + str(k) + " is out of range (" + str(acc.count) +
                         " elements)");
                for (int c = 0; c < have; ++c) out[std::size_t(i) * components + c] = decode(val + k * element + std::size_t(c) * size);
            }
        }
        return out;
    }

    // `need` bytes at `offset` in buffer view `view`, checked to lie inside it and its buffer.
    const std::uint8_t* viewBytes(int view, std::int64_t offset, std::size_t need, const std::string& field)
    {
        if (view < 0 || view >= int(_m.bufferViews.size())) fail(field + ": buffer view " + std::to_string(view) + " does not exist");
        const tinygltf::BufferView& bv = _m.bufferViews[view];
        if (bv.buffer < 0 || bv.buffer >= int(_m.buffers.size()))
            fail(field + ": buffer view " + std::to_string(view) + " refers to buffer " + std::to_string(bv.buffer) +
                 ", which does not exist");
        const tinygltf::Buffer& buf = _m.buffers[bv.buffer];
        if (offset < 0 || bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset ||
            std::uint64_t(offset) > bv.byteLength || need > bv.byteLength - std::size_t(offset))
            fail(field + ": needs " + str(need) + " bytes at offset " + std::to_string(offset) + " of buffer view " + std::to_string(view) +
                 " (" + str(bv.byteLength) + " bytes): the view or its buffer is too short");
        return buf.data.data() + bv.byteOffset + std::size_t(offset);
    }

    std::vector<std::uint32_t> indices(int a, const std::string& field)
    {
        const tinygltf::Accessor& acc = accessor(a, field);
        if (acc.type != TINYGLTF_TYPE_SCALAR) fail(field + ": accessor " + std::to_string(a) + " is not SCALAR");
        int size = 0;
        switch (acc.componentType)
        {
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: size = 1; break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: size = 2; break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: size = 4; break;
            default: fail(field + ": accessor " + std::to_string(a) + " has component type " + componentName(acc.componentType) +
                          ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
        }
        const std::uint8_t* base;
        std::size_t stride;
        bytesOf(acc, a, field, base, stride);
        std::vector<std::uint32_t> out(acc.count);
        for (std::size_t e = 0; e < acc.count; ++e)
        {
            const std::uint8_t* p = base + e * stride;
            if (size == 1) out[e] = p[0];
            else if (size == 2) { std::uint16_t s; std::memcpy(&s, p, 2); out[e] = s; }
            else std::memcpy(&out[e], p, 4);
        }
        return out;
    }

    const tinygltf::Accessor& accessor(int a, const std::string& field, bool sparseAllowed = false)
    {
        if (a < 0 || a >= int(_m.accessors.size())) fail(field + ": accessor " + std::to_string(a) + " does not exist (" + str(_m.accessors.size()) + " accessors)");
        const tinygltf::Accessor& acc = _m.accessors[a];
        if (acc.sparse.isSparse && !sparseAllowed)
            fail(field + ": accessor " + std::to_string(a) + " is sparse, which indices may not be here");
        return acc;
    }

    // Checks the accessor's byte range against its view and buffer.
    void bytesOf(const tinygltf::Accessor& acc, int a, const std::string& field, const std::uint8_t*& base, std::size_t& stride)
    {
        if (acc.bufferView < 0 || acc.bufferView >= int(_m.bufferViews.size()))
            fail(field + ": accessor " + std::to_string(a) + " refers to buffer view " + std::to_string(acc.bufferView) + ", which does not exist");
        const tinygltf::BufferView& bv = _m.bufferViews[acc.bufferView];
        if (bv.buffer < 0 || bv.buffer >= int(_m.buffers.size()))
            fail(field + ": buffer view " + std::to_string(acc.bufferView) + " refers to buffer " + std::to_string(bv.buffer) + ", which does not exist");
        const tinygltf::Buffer& buf = _m.buffers[bv.buffer];
        const int elementSize = tinygltf::GetComponentSizeInBytes(std::uint32_t(acc.componentType)) *
                                tinygltf::GetNumComponentsInType(std::uint32_t(acc.type));
        if (elementSize <= 0) fail(field + ": accessor " + std::to_string(a) + " has an invalid type or component type");
        stride = bv.byteStride ? bv.byteStride : std::size_t(elementSize);
        const std::size_t need = acc.count == 0 ? 0 : (acc.count - 1) * stride + std::size_t(elementSize);
        if (acc.count > (std::size_t(1) << 31) || bv.byteOffset > buf.data.size() || acc.byteOffset > bv.byteLength ||
            need > bv.byteLength - acc.byteOffset || bv.byteLength > buf.data.size() - bv.byteOffset)
            fail(field + ": accessor " + std::to_string(a) + " needs " + str(need) + " bytes at offset " + str(bv.byteOffset + acc.byteOffset) +
                 " of buffer " + std::to_string(bv.buffer) + ", which has " + str(buf.data.size()) + " (view " + std::to_string(acc.bufferView) +
                 " is " + str(bv.byteLength) + " bytes): the buffer is missing or too short");
        base = buf.data.data() + bv.byteOffset + acc.byteOffset;
    }

    osg::ref_ptr<osg::Node> mesh(int index)
    {
        if (index < 0 || index >= int(_m.meshes.size())) fail("mesh " + std::to_string(index) + ": does not exist (" + str(_m.meshes.size()) + " meshes)");
        const tinygltf::Mesh& mesh = _m.meshes[index];
        osg::ref_ptr<osg::Geode> geode = new osg::Geode;
        geode->setName(mesh.name);
        for (std::size_t p = 0; p < mesh.primitives.size(); ++p)
            geode->addDrawable(primitive(mesh.primitives[p], "mesh " + std::to_string(index) + " primitive " + str(p)).get());
        return geode;
    }

    osg::ref_ptr<osg::Geometry> primitive(const tinygltf::Primitive& prim, const std::string& where)
    {
        auto attr = prim.attributes.find("POSITION");
        if (attr == prim.attributes.end()) fail(where + ": has no POSITION attribute");
        const std::vector<float> pos = floats(attr->second, 3, where + " POSITION");
        const std::size_t n = pos.size() / 3;
        osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array(n);
        for (std::size_t i = 0; i < n; ++i)
        {
            (*v)[i].set(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
            if (!(*v)[i].valid() || !std::isfinite((*v)[i].x()) || !std::isfinite((*v)[i].y()) || !std::isfinite((*v)[i].z()))
            {
                std::ostringstream s;
                s << where << " POSITION: vertex " << i << " is (" << pos[3 * i] << ", " << pos[3 * i + 1] << ", " << pos[3 * i + 2] << "), not finite";
                fail(s.str());
            }
        }
        osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
        g->setVertexArray(v.get());

        bool haveNormals = false;
        if ((attr = prim.attributes.find("NORMAL")) != prim.attributes.end())
        {
            const std::vector<float> nn = floats(attr->second, 3, where + " NORMAL");
            if (nn.size() != pos.size()) fail(where + " NORMAL: " + str(nn.size() / 3) + " normals for " + str(n) + " vertices");
            osg::ref_ptr<osg::Vec3Array> na = new osg::Vec3Array(n);
            for (std::size_t i = 0; i < n; ++i) (*na)[i].set(nn[3 * i], nn[3 * i + 1], nn[3 * i + 2]);
            g->setNormalArray(na.get(), osg::Array::BIND_PER_VERTEX);
            haveNormals = true;
        }
        // Without a material glTF's default one applies: white, so COLOR_0 alone is the colour.
        static const tinygltf::Material defaultMaterial;
        const tinygltf::Material* mat = nullptr;
        if (prim.material >= 0)
        {
            if (prim.material >= int(_m.materials.size())) fail(where + ": material " + std::to_string(prim.material) + " does not exist");
            mat = &_m.materials[prim.material];
        }
        const BaseColor base = baseColor(mat ? *mat : defaultMaterial, where);
        const int texcoordSet = base.texCoord;
        if ((attr = prim.attributes.find("TEXCOORD_" + std::to_string(texcoordSet))) != prim.attributes.end())
        {
            const std::vector<float> t = floats(attr->second, 2, where + " TEXCOORD_" + std::to_string(texcoordSet));
            if (t.size() / 2 != n) fail(where + " TEXCOORD: " + str(t.size() / 2) + " texcoords for " + str(n) + " vertices");
            osg::ref_ptr<osg::Vec2Array> ta = new osg::Vec2Array(n);
            // KHR_texture_transform applied to the coordinates themselves, so that everything
            // that draws or bakes the geometry sees it without a texture matrix.
            for (std::size_t i = 0; i < n; ++i) (*ta)[i] = base.transform.apply(t[2 * i], t[2 * i + 1]);
            g->setTexCoordArray(0, ta.get(), osg::Array::BIND_PER_VERTEX);
        }
        if ((attr = prim.attributes.find("COLOR_0")) != prim.attributes.end())
        {
            const std::vector<float> c = floats(attr->second, 4, where + " COLOR_0");
            if (c.size() / 4 != n) fail(where + " COLOR_0: " + str(c.size() / 4) + " colours for " + str(n) + " vertices");
            osg::ref_ptr<osg::Vec4Array> ca = new osg::Vec4Array(n);
            for (std::size_t i = 0; i < n; ++i) (*ca)[i].set(c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]);
            g->setColorArray(ca.get(), osg::Array::BIND_PER_VERTEX);
        }

        GLenum mode;
        switch (prim.mode)
        {
            case TINYGLTF_MODE_POINTS: mode = GL_POINTS; break;
            case TINYGLTF_MODE_LINE: mode = GL_LINES; break;
            case TINYGLTF_MODE_LINE_LOOP: mode = GL_LINE_LOOP; break;
            case TINYGLTF_MODE_LINE_STRIP: mode = GL_LINE_STRIP; break;
            case -1:
            case TINYGLTF_MODE_TRIANGLES: mode = GL_TRIANGLES; break;
            case TINYGLTF_MODE_TRIANGLE_STRIP: mode = GL_TRIANGLE_STRIP; break;
            case TINYGLTF_MODE_TRIANGLE_FAN: mode = GL_TRIANGLE_FAN; break;
            default: fail(where + ": mode " + std::to_string(prim.mode) + " is not a glTF primitive mode (0 to 6)");
        }
        // Whole primitives only: OSG's triangle functors read count rounded up to the next
        // whole triangle (found by fuzz_gltf: four TRIANGLES indices read past the array).
        auto checkCount = [&](std::size_t count, const char* what) {
            const bool ok = mode == GL_TRIANGLES ? count % 3 == 0
                            : mode == GL_LINES   ? count % 2 == 0
                            : mode == GL_TRIANGLE_STRIP || mode == GL_TRIANGLE_FAN ? count == 0 || count >= 3
                            : mode == GL_LINE_STRIP || mode == GL_LINE_LOOP        ? count == 0 || count >= 2
                                                                                   : true;
            if (!ok) fail(where + ": " + str(count) + " " + what + " do not make whole primitives of mode " + std::to_string(prim.mode < 0 ? 4 : prim.mode));
        };
        if (prim.indices >= 0)
        {
            const std::vector<std::uint32_t> idx = indices(prim.indices, where + " indices");
            checkCount(idx.size(), "indices");
            for (std::size_t k = 0; k < idx.size(); ++k)
                if (idx[k] >= n)
                    fail(where + " indices: index " + std::to_string(idx[k]) + " at position " + str(k) + " is out of range (" + str(n) + " vertices)");
            osg::ref_ptr<osg::DrawElementsUInt> de = new osg::DrawElementsUInt(mode, idx.begin(), idx.end());
            g->addPrimitiveSet(de.get());
        }
        else
        {
            checkCount(n, "vertices");
            g->addPrimitiveSet(new osg::DrawArrays(mode, 0, GLsizei(n)));
        }

        if (mat || g->getColorArray()) applyMaterial(*g, mat ? *mat : defaultMaterial, base, where);
        // osgUtil's smoother sorts vertices by position: a NaN there breaks its ordering (found
        // by fuzz_gltf: a crash inside osgUtil). Such geometry keeps no normals; the baker drops
        // its non-finite triangles anyway.
        bool finite = true;
        for (float x : pos) finite = finite && std::isfinite(x);
        if (!haveNormals && finite && (mode == GL_TRIANGLES || mode == GL_TRIANGLE_STRIP || mode == GL_TRIANGLE_FAN))
            osgUtil::SmoothingVisitor::smooth(*g);
        return g;
    }

    // The material as fixed function draws it. glTF's base colour is factor x texture x COLOR_0:
    // the factor goes into the vertex colours where there are some (colour mode DIFFUSE), else
    // into the material's diffuse; ambient is a fifth of it. Emission is the emissive factor,
    // times the emissive texture's mean colour where there is one (fixed function has no unit
    // for it). MASK is an alpha test at alphaCutoff, BLEND blending in the transparent bin;
    // KHR_materials_unlit draws the base colour with lighting off.
    void applyMaterial(osg::Geometry& g, const tinygltf::Material& m, const BaseColor& base, const std::string& where)
    {
        const osg::Vec4 color = base.factor;
        osg::StateSet* ss = g.getOrCreateStateSet();
        auto* vertexColors = dynamic_cast<osg::Vec4Array*>(g.getColorArray());
        if (vertexColors)
            for (osg::Vec4& c : *vertexColors) c = osg::componentMultiply(c, color);
        const bool unlit = m.extensions.count("KHR_materials_unlit") > 0;
        if (unlit)
        {
            ss->setMode(GL_LIGHTING, osg::StateAttribute::OFF);
            if (!vertexColors)
            {
                osg::ref_ptr<osg::Vec4Array> one = new osg::Vec4Array(1);
                (*one)[0] = color;
                g.setColorArray(one.get(), osg::Array::BIND_OVERALL);
            }
        }
        else
        {
            osg::ref_ptr<osg::Material> om = new osg::Material;
            om->setDiffuse(osg::Material::FRONT_AND_BACK, color);
            om->setAmbient(osg::Material::FRONT_AND_BACK, color * 0.2f);
            if (vertexColors) om->setColorMode(osg::Material::DIFFUSE);
            osg::Vec4 emission(0, 0, 0, 1);
            if (m.emissiveFactor.size() == 3)
                emission.set(float(m.emissiveFactor[0]), float(m.emissiveFactor[1]), float(m.emissiveFactor[2]), 1.0f);
            const auto strength = m.extensions.find("KHR_materials_emissive_strength");
            if (strength != m.extensions.end() && strength->second.IsObject() && strength->second.Has("emissiveStrength"))
            {
                const tinygltf::Value& x = strength->second.Get("emissiveStrength");
                if (!x.IsNumber() || !(x.GetNumberAsDouble() >= 0.0))
                    fail(where + " KHR_materials_emissive_strength emissiveStrength: is not a number of 0 or more");
                const float k = float(x.GetNumberAsDouble());
                emission.set(emission.r() * k, emission.g() * k, emission.b() * k, 1.0f);
            }
            if (!emission.valid()) fail(where + " emissiveFactor: has a value that is not finite");
            if (m.emissiveTexture.index >= 0 && emission != osg::Vec4(0, 0, 0, 1))
                emission = osg::componentMultiply(emission, meanColor(m.emissiveTexture.index, where + " emissive texture"));
            om->setEmission(osg::Material::FRONT_AND_BACK, emission);
            ss->setAttribute(om.get());
        }
        if (m.doubleSided) ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF);
        if (m.alphaMode == "MASK")
        {
            if (!std::isfinite(m.alphaCutoff)) fail(where + " alphaCutoff: is not finite");
            ss->setAttributeAndModes(new osg::AlphaFunc(osg::AlphaFunc::GEQUAL, float(m.alphaCutoff)), osg::StateAttribute::ON);
        }
        else if (m.alphaMode == "BLEND")
        {
            ss->setAttributeAndModes(new osg::BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA), osg::StateAttribute::ON);
            ss->setRenderingHint(osg::StateSet::TRANSPARENT_BIN);
        }
        else if (m.alphaMode != "OPAQUE" && !m.alphaMode.empty())
            fail(where + " alphaMode: \"" + m.alphaMode + "\" is not OPAQUE, MASK or BLEND");
        if (base.texture >= 0)
            if (osg::ref_ptr<osg::Texture2D> tex = texture(base.texture, where)) ss->setTextureAttributeAndModes(0, tex.get());
    }

    // The base colour: pbrMetallicRoughness's, or where the material has it the diffuse of
    // KHR_materials_pbrSpecularGlossiness (older exporters' models), which takes its place.
    BaseColor baseColor(const tinygltf::Material& m, const std::string& where)
    {
        BaseColor b;
        const auto sg = m.extensions.find("KHR_materials_pbrSpecularGlossiness");
        if (sg == m.extensions.end())
        {
            const std::vector<double>& f = m.pbrMetallicRoughness.baseColorFactor;
            if (f.size() == 4) b.factor.set(float(f[0]), float(f[1]), float(f[2]), float(f[3]));
            if (!b.factor.valid()) fail(where + " baseColorFactor: has a value that is not finite");
            const tinygltf::TextureInfo& t = m.pbrMetallicRoughness.baseColorTexture;
            b.texture = t.index;
            b.texCoord = std::max(0, t.texCoord);
            const auto e = t.extensions.find("KHR_texture_transform");
            if (e != t.extensions.end()) b.transform = uvTransform(e->second, where + " base colour texture KHR_texture_transform");
        }
        else
        {
            const std::string field = where + " KHR_materials_pbrSpecularGlossiness";
            const tinygltf::Value& v = sg->second;
            if (!v.IsObject()) fail(field + ": is not an object");
            if (v.Has("diffuseFactor"))
            {
                const tinygltf::Value& f = v.Get("diffuseFactor");
                if (!f.IsArray() || f.ArrayLen() != 4) fail(field + " diffuseFactor: expected an array of four numbers");
                for (int k = 0; k < 4; ++k)
                {
                    if (!f.Get(k).IsNumber() || !std::isfinite(f.Get(k).GetNumberAsDouble()))
                        fail(field + " diffuseFactor: has a value that is not a finite number");
                    b.factor[k] = float(f.Get(k).GetNumberAsDouble());
                }
            }
            if (v.Has("diffuseTexture"))
            {
                const tinygltf::Value& t = v.Get("diffuseTexture");
                if (!t.IsObject() || !t.Has("index") || !t.Get("index").IsInt() || t.Get("index").GetNumberAsInt() < 0)
                    fail(field + " diffuseTexture: expected an object with a texture index");
                b.texture = t.Get("index").GetNumberAsInt();
                if (t.Has("texCoord"))
                {
                    if (!t.Get("texCoord").IsInt() || t.Get("texCoord").GetNumberAsInt() < 0 || t.Get("texCoord").GetNumberAsInt() > 255)
                        fail(field + " diffuseTexture texCoord: is not a texture coordinate set (0 to 255)");
                    b.texCoord = t.Get("texCoord").GetNumberAsInt();
                }
                if (t.Has("extensions") && t.Get("extensions").IsObject() && t.Get("extensions").Has("KHR_texture_transform"))
                    b.transform =
                        uvTransform(t.Get("extensions").Get("KHR_texture_transform"), field + " diffuseTexture KHR_texture_transform");
            }
        }
        if (b.transform.texCoord >= 0) b.texCoord = b.transform.texCoord;
        return b;
    }

    UvTransform uvTransform(const tinygltf::Value& v, const std::string& field)
    {
        UvTransform u;
        if (!v.IsObject()) fail(field + ": is not an object");
        auto number = [&](const tinygltf::Value& x, const std::string& name) {
            if (!x.IsNumber() || !std::isfinite(x.GetNumberAsDouble())) fail(field + " " + name + ": is not a finite number");
            return x.GetNumberAsDouble();
        };
        auto pair = [&](const char* key, double& a, double& b) {
            if (!v.Has(key)) return;
            const tinygltf::Value& p = v.Get(key);
            if (!p.IsArray() || p.ArrayLen() != 2) fail(field + " " + key + ": expected an array of two numbers");
            a = number(p.Get(0), key);
            b = number(p.Get(1), key);
        };
        pair("offset", u.ox, u.oy);
        pair("scale", u.sx, u.sy);
        if (v.Has("rotation")) u.rotation = number(v.Get("rotation"), "rotation");
        if (v.Has("texCoord"))
        {
            const double c = number(v.Get("texCoord"), "texCoord");
            if (c < 0 || c > 255 || c != std::floor(c))
                fail(field + " texCoord: " + std::to_string(c) + " is not a texture coordinate set (0 to 255)");
            u.texCoord = int(c);
        }
        return u;
    }

    // The decoded 8-bit image of texture `t`, checked.
    // Texture `t`'s decoded image as 8-bit RGB or RGBA (16-bit images keep their high bytes), or
    // false with a warning where it has none this reader can draw (left empty by loadImage).
    bool pixels8(int t, const std::string& where, int& w, int& h, int& components, std::vector<unsigned char>& out)
    {
        if (t >= int(_m.textures.size())) fail(where + ": texture " + std::to_string(t) + " does not exist");
        const int src = _m.textures[t].source;
        if (src < 0 || src >= int(_m.images.size())) fail(where + ": image " + std::to_string(src) + " does not exist");
        const tinygltf::Image& im = _m.images[src];
        const std::size_t bytes = im.bits == 16 ? 2 : 1;
        if (im.width <= 0 || im.height <= 0 || im.image.empty() || (im.component != 3 && im.component != 4) ||
            (im.bits != 8 && im.bits != 16) ||
            im.image.size() != std::size_t(im.width) * std::size_t(im.height) * std::size_t(im.component) * bytes)
        {
            if (_unusable.insert(src).second)
                OSG_WARN << "osgdb_gltf: " << _file << ": " << where << ": image " << src << " has no pixels this reader can draw ("
                         << im.width << " x " << im.height << ", " << im.component << " components of " << im.bits
                         << " bits); drawn without it" << std::endl;
            return false;
        }
        w = im.width;
        h = im.height;
        components = im.component;
        out.resize(im.image.size() / bytes);
        for (std::size_t i = 0; i < out.size(); ++i) out[i] = im.image[i * bytes + bytes - 1]; // little-endian: the high byte last
        return true;
    }

    // Texture `t`'s mean colour, or white where it has no pixels (the factor alone).
    osg::Vec4 meanColor(int t, const std::string& where)
    {
        int w = 0, h = 0, c = 0;
        std::vector<unsigned char> px;
        if (!pixels8(t, where, w, h, c, px)) return osg::Vec4(1, 1, 1, 1);
        double sum[3] = {0, 0, 0};
        const std::size_t texels = std::size_t(w) * std::size_t(h);
        for (std::size_t i = 0; i < texels; ++i)
            for (int k = 0; k < 3; ++k) sum[k] += px[i * std::size_t(c) + std::size_t(k)];
        return osg::Vec4(float(sum[0] / (255.0 * texels)), float(sum[1] / (255.0 * texels)), float(sum[2] / (255.0 * texels)), 1.0f);
    }

    osg::ref_ptr<osg::Texture2D> texture(int t, const std::string& where)
    {
        auto found = _textures.find(t);
        if (found != _textures.end()) return found->second;
        int w = 0, h = 0, components = 0;
        std::vector<unsigned char> px;
        if (!pixels8(t, where + " base colour texture", w, h, components, px)) return _textures[t] = nullptr;
        osg::ref_ptr<osg::Image> img = new osg::Image;
        const GLenum format = components == 4 ? GL_RGBA : GL_RGB;
        unsigned char* data = new unsigned char[px.size()];
        std::memcpy(data, px.data(), px.size());
        img->setImage(w, h, 1, format, format, GL_UNSIGNED_BYTE, data, osg::Image::USE_NEW_DELETE);
        // Uploaded as decoded, row 0 (the image's top) at t = 0: that is where glTF puts v = 0.
        osg::ref_ptr<osg::Texture2D> tex = new osg::Texture2D(img.get());
        // The sampler: wrap modes and filters as given (glTF's defaults: repeat, and filters
        // left to the viewer: trilinear here).
        osg::Texture::WrapMode wrap[2] = {osg::Texture::REPEAT, osg::Texture::REPEAT};
        osg::Texture::FilterMode minFilter = osg::Texture::LINEAR_MIPMAP_LINEAR, magFilter = osg::Texture::LINEAR;
        const int sampler = _m.textures[t].sampler;
        if (sampler >= int(_m.samplers.size()))
            fail(where + " base colour texture: sampler " + std::to_string(sampler) + " does not exist");
        if (sampler >= 0)
        {
            const tinygltf::Sampler& sm = _m.samplers[sampler];
            const int given[2] = {sm.wrapS, sm.wrapT};
            for (int k = 0; k < 2; ++k)
            {
                switch (given[k])
                {
                case TINYGLTF_TEXTURE_WRAP_REPEAT: wrap[k] = osg::Texture::REPEAT; break;
                case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: wrap[k] = osg::Texture::CLAMP_TO_EDGE; break;
                case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: wrap[k] = osg::Texture::MIRROR; break;
                default:
                    fail(where + " sampler " + std::to_string(sampler) + (k ? " wrapT: " : " wrapS: ") + std::to_string(given[k]) +
                         " is not a glTF wrap mode");
                }
            }
            switch (sm.minFilter)
            {
            case -1: break;
            case TINYGLTF_TEXTURE_FILTER_NEAREST: minFilter = osg::Texture::NEAREST; break;
            case TINYGLTF_TEXTURE_FILTER_LINEAR: minFilter = osg::Texture::LINEAR; break;
            case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST: minFilter = osg::Texture::NEAREST_MIPMAP_NEAREST; break;
            case TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_NEAREST: minFilter = osg::Texture::LINEAR_MIPMAP_NEAREST; break;
            case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR: minFilter = osg::Texture::NEAREST_MIPMAP_LINEAR; break;
            case TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR: minFilter = osg::Texture::LINEAR_MIPMAP_LINEAR; break;
            default:
                fail(where + " sampler " + std::to_string(sampler) + " minFilter: " + std::to_string(sm.minFilter) +
                     " is not a glTF filter");
            }
            switch (sm.magFilter)
            {
            case -1: break;
            case TINYGLTF_TEXTURE_FILTER_NEAREST: magFilter = osg::Texture::NEAREST; break;
            case TINYGLTF_TEXTURE_FILTER_LINEAR: magFilter = osg::Texture::LINEAR; break;
            default:
                fail(where + " sampler " + std::to_string(sampler) + " magFilter: " + std::to_string(sm.magFilter) +
                     " is not a glTF magnification filter");
            }
        }
        tex->setWrap(osg::Texture::WRAP_S, wrap[0]);
        tex->setWrap(osg::Texture::WRAP_T, wrap[1]);
        tex->setFilter(osg::Texture::MIN_FILTER, minFilter);
        tex->setFilter(osg::Texture::MAG_FILTER, magFilter);
        _textures[t] = tex;
        return tex;
    }
};

}

class ReaderWriterGLTF : public osgDB::ReaderWriter
{
public:
    ReaderWriterGLTF()
    {
        supportsExtension("gltf", "glTF 2.0 (JSON, embedded or external buffers)");
        supportsExtension("glb", "glTF 2.0 binary");
    }

    const char* className() const override { return "glTF 2.0 reader (osgRelief, tinygltf)"; }

    // osgconv asks for objects: a glTF scene is a node.
    ReadResult readObject(const std::string& file, const Options* options) const override { return readNode(file, options); }

    ReadResult readNode(const std::string& file, const Options* options) const override
    {
        const std::string ext = osgDB::getLowerCaseFileExtension(file);
        if (!acceptsExtension(ext)) return ReadResult::FILE_NOT_HANDLED;
        const std::string path = osgDB::findDataFile(file, options);
        if (path.empty()) return ReadResult::FILE_NOT_FOUND;

        tinygltf::Model model;
        std::string err, warn;
        bool ok;
        if (ext == "glb")
        {
            std::ifstream in(path, std::ios::binary);
            const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            if (!in.good() && !in.eof()) return ReadResult(path + ": cannot be read");
            ok = loadModel(bytes.data(), bytes.size(), true, osgDB::getFilePath(path), model, warn, err, fileImageBudget());
        }
        else
        {
            ImageBudget images = fileImageBudget();
            images.model = &model;
            ok = makeLoader(images).LoadASCIIFromFile(&model, &err, &warn, path);
        }
        if (!warn.empty()) OSG_NOTICE << "osgdb_gltf: " << path << ": " << warn << std::endl;
        // Compressed geometry this reader cannot decode leaves accessors without data, which
        // tinygltf or the conversion refuses: the error then says which extension it was.
        auto compressedHint = [&path]() {
            const char* compressed =
                firstMentioned(path, {"KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression"});
            return compressed ? std::string("; the file uses ") + compressed +
                    ", compressed geometry this reader does not decode: decompress it first (for example with gltf-transform or gltfpack)"
                              : std::string();
        };
        if (!ok) return ReadResult(path + ": " + (err.empty() ? std::string("tinygltf could not parse it") : err) + compressedHint());
        try
        {
            Converter c(model, path);
            osg::ref_ptr<osg::Node> root = c.scene();
            root->setName(root->getName().empty() ? osgDB::getSimpleFileName(path) : root->getName());
            // Where it came from, so that writing it as a .relief can record its source.
            root->setUserValue("osgRelief.source", osgDB::getRealPath(path));
            return root.release();
        }
        catch (const Failure& f)
        {
            const std::string why = f.what + compressedHint();
            OSG_WARN << "osgdb_gltf: " << path << ": " << why << std::endl;
            return ReadResult(path + ": " + why);
        }
    }
};

// The conversion from bytes in memory, for the fuzzer (fuzz/fuzz_gltf.cpp includes this file
// with OSGRELIEF_GLTF_FUZZ defined): glb when it starts with the glTF magic, JSON otherwise.
osg::ref_ptr<osg::Node> osgReliefGltfFromMemory(const unsigned char* data, std::size_t size, std::string& error)
{
    tinygltf::Model model;
    std::string warn;
    const bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
    // Images within what an input of the fuzzer's size should need (4M texels, 8M in all), so
    // that a header's claim is refused before the fuzzer's memory limit is reached.
    if (!loadModel(data, size, glb, "", model, warn, error, ImageBudget{std::uint64_t(1) << 22, std::uint64_t(1) << 23})) return nullptr;
    try
    {
        return Converter(model).scene();
    }
    catch (const Failure& f)
    {
        error = f.what;
        return nullptr;
    }
}

// osgDB looks for osgdb_<extension>: the same reader is built as osgdb_gltf and osgdb_glb.
#ifdef OSGRELIEF_GLTF_FUZZ
#elif defined(OSGRELIEF_GLB_PLUGIN)
REGISTER_OSGPLUGIN(glb, ReaderWriterGLTF)
#else
REGISTER_OSGPLUGIN(gltf, ReaderWriterGLTF)
#endif
