#include <osgRelief/ReliefImposter>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/SafetyRadius>
#include <osgRelief/ShaderSource>
#include "ShaderConstants.h"
#include "Quantize.h"
#include "GlmOsg.h"

#include <osg/CullFace>
#include <osg/GLExtensions>
#include <osg/LightModel>
#include <osg/Material>
#include <osg/BlendFunc>
#include <osg/Texture2DArray>
#include <osgUtil/CullVisitor>
#include <osgUtil/RenderBin>
#include <osg/Geode>
#include <osg/Geometry>
#include <osg/MatrixTransform>
#include <osg/Program>
#include <osg/Texture2D>
#include <osg/observer_ptr>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <mutex>

namespace osgRelief {
namespace {
// The render bin of opaque imposters: osgUtil's RenderBin sorted front to back, registered once
// when the library loads.
struct FrontToBackBinRegistration
{
    FrontToBackBinRegistration()
    {
        osgUtil::RenderBin::addRenderBinPrototype(ReliefImposter::kFrontToBackBinName,
                                                  new osgUtil::RenderBin(osgUtil::RenderBin::SORT_FRONT_TO_BACK));
    }
} frontToBackBinRegistration;

// A texture array with two OSG 3.6 faults worked around. Its images carry their own mipmap
// chains: OSG allocates such levels with glTexImage3D after glTexStorage3D has made the texture
// immutable (an error on every context with texture storage), and its own generation of mipmaps
// asks a non-power-of-two array for one level too many; with storage the levels exist already
// and are only filled. And released, it marks its images modified: otherwise a later context
// given the same id (a new headless window) binds a new texture object that is never filled,
// and every fetch reads zero (tests/test_imposter.cpp, a new view of one imposter).
class ReliefTextureArray : public osg::Texture2DArray
{
public:
    ReliefTextureArray() = default;
    ReliefTextureArray(const ReliefTextureArray& other, const osg::CopyOp& copyop = osg::CopyOp::SHALLOW_COPY)
        : osg::Texture2DArray(other, copyop)
    {}
    META_StateAttribute(osgRelief, ReliefTextureArray, TEXTURE);

    void allocateMipmap(osg::State& state) const override
    {
        const osg::GLExtensions* ext = state.get<osg::GLExtensions>();
        if (ext && ext->isTextureStorageEnabled) return;
        osg::Texture2DArray::allocateMipmap(state);
    }

    void releaseGLObjects(osg::State* state) const override
    {
        osg::Texture2DArray::releaseGLObjects(state);
        for (unsigned k = 0; k < getNumImages(); ++k)
            if (const osg::Image* image = getImage(k)) const_cast<osg::Image*>(image)->dirty();
    }
};

// One image per view, stacked into a texture array (views of one drawable share its size).
osg::ref_ptr<osg::Texture2DArray> layered(const std::vector<osg::ref_ptr<osg::Image>>& images, bool linear, bool mipmap)
{
    osg::ref_ptr<osg::Texture2DArray> t = new ReliefTextureArray;
    t->setSourceFormat(GLenum(images[0]->getPixelFormat()));
    t->setSourceType(GLenum(images[0]->getDataType()));
    t->setTextureSize(images[0]->s(), images[0]->t(), int(images.size()));
    for (std::size_t k = 0; k < images.size(); ++k) t->setImage(unsigned(k), images[k].get());
    t->setFilter(osg::Texture::MIN_FILTER,
                 mipmap       ? osg::Texture::LINEAR_MIPMAP_LINEAR
                     : linear ? osg::Texture::LINEAR
                              : osg::Texture::NEAREST);
    t->setFilter(osg::Texture::MAG_FILTER, linear ? osg::Texture::LINEAR : osg::Texture::NEAREST);
    t->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
    t->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
    t->setWrap(osg::Texture::WRAP_R, osg::Texture::CLAMP_TO_EDGE);
    t->setResizeNonPowerOfTwoHint(false);
    t->setUseHardwareMipMapGeneration(false); // the images carry their mipmaps (rgbaImage)
    return t;
}

osg::ref_ptr<osg::Image> floatImage(int w, int h, const std::vector<float>& values)
{
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(w, h, 1, GL_RED, GL_FLOAT);
    image->setInternalTextureFormat(GL_R32F);
    float* d = reinterpret_cast<float*>(image->data());
    std::fill(d, d + std::size_t(w) * h, 0.0f);
    std::copy(values.begin(), values.begin() + std::ptrdiff_t(std::min(values.size(), std::size_t(w) * h)), d);
    return image;
}

// Depths (heights, pyramid maxima, surfaces) as 16-bit unsigned normalized, R16: the file's
// own encoding (Quantize.h), so an asset draws the same as baked and as read back, in half the
// memory of R32F.
osg::ref_ptr<osg::Image> unorm16Image(int w, int h, const std::vector<std::uint16_t>& values)
{
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(w, h, 1, GL_RED, GL_UNSIGNED_SHORT);
    image->setInternalTextureFormat(GL_R16);
    auto* d = reinterpret_cast<std::uint16_t*>(image->data());
    std::fill(d, d + std::size_t(w) * h, std::uint16_t(0));
    std::copy(values.begin(), values.begin() + std::ptrdiff_t(std::min(values.size(), std::size_t(w) * h)), d);
    return image;
}

// Bytes as R8 (unsigned normalized), fetched at their texel: material indices, carve codes.
osg::ref_ptr<osg::Image> r8Image(int w, int h, const std::vector<std::uint8_t>& values)
{
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(w, h, 1, GL_RED, GL_UNSIGNED_BYTE);
    image->setInternalTextureFormat(GL_R8);
    std::fill(image->data(), image->data() + std::size_t(w) * h, std::uint8_t(0));
    std::copy(values.begin(), values.begin() + std::ptrdiff_t(std::min(values.size(), std::size_t(w) * h)), image->data());
    return image;
}

std::vector<std::uint16_t> unorm16(const std::vector<float>& values, bool up)
{
    std::vector<std::uint16_t> q(values.size());
    for (std::size_t t = 0; t < values.size(); ++t) q[t] = detail::depthUnorm16(values[t], up);
    return q;
}

// The normals' (and surface's) size: their own, or the heights' (version 1).
int normalWidth(const ReliefView& v) { return v.normalWidth ? v.normalWidth : v.heights.width(); }
int normalHeight(const ReliefView& v) { return v.normalHeight ? v.normalHeight : v.heights.height(); }

// Normals as 8-bit signed normalized, RGBA8_SNORM (A unused; an RGB8 texel is padded to four
// bytes anyway): the file's encoding, a third of RGB32F's memory.
osg::ref_ptr<osg::Image> normalImage(const ReliefView& v)
{
    const int W = v.normals.empty() ? 1 : normalWidth(v), H = v.normals.empty() ? 1 : normalHeight(v);
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(W, H, 1, GL_RGBA, GL_BYTE);
    image->setInternalTextureFormat(GL_RGBA8_SNORM);
    auto* d = reinterpret_cast<std::int8_t*>(image->data());
    for (std::size_t t = 0; t < std::size_t(W) * H; ++t)
    {
        for (int k = 0; k < 3; ++k) d[4 * t + k] = v.normals.empty() ? 0 : detail::normalSnorm8(v.normals[t][k]);
        d[4 * t + 3] = 0;
    }
    return image;
}

// RGBA8 at the colour resolution: `bytes`, or one texel of `fill` when there are none; with the
// whole mipmap chain built here (a 2 x 2 mean per level, clamped at odd edges: RGB is
// premultiplied by coverage, so covered texels only are averaged), as OSG's own generation of
// mipmaps for non-power-of-two texture arrays fails on Mesa.
osg::ref_ptr<osg::Image> rgbaImage(int w, int h, const std::vector<std::uint8_t>& bytes, std::uint8_t fill)
{
    w = std::max(1, w);
    h = std::max(1, h);
    std::vector<std::uint8_t> level(std::size_t(w) * h * 4, fill);
    if (bytes.size() == level.size()) level = bytes;
    std::vector<std::uint8_t> all = level;
    osg::Image::MipmapDataType offsets;
    for (int lw = w, lh = h; lw > 1 || lh > 1;)
    {
        const int nw = std::max(1, lw / 2), nh = std::max(1, lh / 2);
        std::vector<std::uint8_t> next(std::size_t(nw) * nh * 4);
        for (int j = 0; j < nh; ++j)
            for (int i = 0; i < nw; ++i)
                for (int k = 0; k < 4; ++k)
                {
                    unsigned sum = 0;
                    for (int b = 0; b < 2; ++b)
                        for (int a = 0; a < 2; ++a)
                            sum += level[(std::size_t(std::min(2 * j + b, lh - 1)) * lw + std::min(2 * i + a, lw - 1)) * 4 + k];
                    next[(std::size_t(j) * nw + i) * 4 + k] = std::uint8_t((sum + 2) / 4);
                }
        offsets.push_back(unsigned(all.size()));
        all.insert(all.end(), next.begin(), next.end());
        level.swap(next);
        lw = nw;
        lh = nh;
    }
    unsigned char* data = new unsigned char[all.size()];
    std::copy(all.begin(), all.end(), data);
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->setImage(w, h, 1, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, data, osg::Image::USE_NEW_DELETE);
    image->setMipmapLevels(offsets);
    return image;
}

// The materials as a float texture, one row each: (inherit, colour mode, lighting, texture),
// then emission, ambient, diffuse, (specular, shininess) for the front and for the back, then
// (blended, hidden, 0, 0), then the part's one vertex colour.
osg::ref_ptr<osg::Texture2D> materialTexture(const std::vector<ReliefMaterial>& materials)
{
    const std::vector<ReliefMaterial> one(1);
    const std::vector<ReliefMaterial>& m = materials.empty() ? one : materials;
    osg::ref_ptr<osg::Image> image = new osg::Image;
    image->allocateImage(11, int(m.size()), 1, GL_RGBA, GL_FLOAT);
    image->setInternalTextureFormat(GL_RGBA32F_ARB);
    for (std::size_t r = 0; r < m.size(); ++r)
    {
        float* d = reinterpret_cast<float*>(image->data(0, int(r)));
        const ReliefMaterial& x = m[r];
        const float head[4] = {x.inherit ? 1.0f : 0.0f, float(x.colorMode), float(x.lighting), float(x.texture)};
        std::copy(head, head + 4, d);
        for (int f = 0; f < 2; ++f)
        {
            float* q = d + 4 + 16 * f;
            for (int k = 0; k < 4; ++k)
            {
                q[k] = x.emission[f][k];
                q[4 + k] = x.ambient[f][k];
                q[8 + k] = x.diffuse[f][k];
                q[12 + k] = k < 3 ? x.specular[f][k] : x.shininess[f];
            }
        }
        const float tail[8] = {x.blend ? 1.0f : 0.0f, x.hidden ? 1.0f : 0.0f, 0.0f, 0.0f, x.vertexColor.r, x.vertexColor.g, x.vertexColor.b, x.vertexColor.a};
        std::copy(tail, tail + 8, d + 36);
    }
    osg::ref_ptr<osg::Texture2D> t = new osg::Texture2D(image.get());
    t->setFilter(osg::Texture::MIN_FILTER, osg::Texture::NEAREST);
    t->setFilter(osg::Texture::MAG_FILTER, osg::Texture::NEAREST);
    t->setResizeNonPowerOfTwoHint(false);
    return t;
}

// Robust: the packed radius the walk reads (min over the texel and its +x, +y neighbours).
std::vector<float> packedRadius(const ReliefView& v)
{
    const int W = v.heights.width(), H = v.heights.height();
    std::vector<float> packed(v.heights.size(), 0.0f);
    if (v.radius.empty()) return packed;
    SafetyRadius r(W, H, v.radiusEpsilon);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) r.set(i, j, v.radius[std::size_t(j) * W + i]);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) packed[std::size_t(j) * W + i] = float(r.packedAt(i, j));
    return packed;
}

// Chooses, per camera, between the view's front faces (conservative depth) and its back faces
// (the eye inside the volume, or so close that the near plane may cut it). Reads only its own
// members: safe with several cameras culling at once.
class ChooseFaces : public osg::NodeCallback
{
public:
    ChooseFaces(const glm::dmat4& toNormalized, double inset, const osg::BoundingBox& proxyBox, osg::StateSet* inside)
        : _toNormalized(toNormalized), _inset(inset), _box(proxyBox), _inside(inside)
    {}

    void operator()(osg::Node* node, osg::NodeVisitor* nv) override
    {
        osgUtil::CullVisitor* cv = nv->asCullVisitor();
        if (!cv)
        {
            traverse(node, nv);
            return;
        }
        const osg::Matrixd& mv = *cv->getModelViewMatrix();
        const osg::Matrixd& p = *cv->getProjectionMatrix();
        bool inside = false;
        if (p(2, 3) != 0.0) // perspective; an orthographic near plane is handled by its own clipping
        {
            const osg::Vec3d eye = osg::Vec3d(0, 0, 0) * osg::Matrixd::inverse(mv);
            const glm::dvec4 h = _toNormalized * glm::dvec4(detail::toGlm(eye), 1.0);
            if (std::fabs(h.w) > 1e-300)
            {
                const glm::dvec3 n = glm::dvec3(h) / h.w;
                inside = n.x >= _inset && n.x <= 1.0 - _inset && n.y >= _inset && n.y <= 1.0 - _inset && n.z >= 0.0 && n.z <= 1.0;
            }
            if (!inside)
            {
                // The near plane can cut the proxy only where a corner of the proxy box lies
                // nearer the eye (along the view axis) than the near plane, or behind the eye.
                // (A test by distance to the eye instead took any imposter within a few near
                // distances of the camera for cut, and drew it from the eye needlessly.)
                const double zNear = std::fabs(p(3, 2) / (p(2, 2) - 1.0));
                for (int c = 0; c < 8 && !inside; ++c)
                {
                    const osg::Vec3d e = _box.corner(c) * mv;
                    inside = -e.z() < zNear * (1.0 + 1e-6);
                }
            }
        }
        if (inside) cv->pushStateSet(_inside.get());
        traverse(node, nv);
        if (inside) cv->popStateSet();
    }

private:
    glm::dmat4 _toNormalized;
    double _inset;
    osg::BoundingBox _box;
    osg::ref_ptr<osg::StateSet> _inside;
};

// The lighting the mesh would get where the imposter is drawn, which GLSL cannot read itself:
// which lights are enabled, GL_LIGHTING, and the light model's flags. Set on the program just
// before the draw, from this context's state, so it is right for every camera and thread.
void setLightingState(osg::State& state, const osg::Program::PerContextProgram& pcp)
{
    static const unsigned maskId = osg::Uniform::getNameID("osgRelief_lightMask");
    static const unsigned lightingId = osg::Uniform::getNameID("osgRelief_lighting");
    static const unsigned modelId = osg::Uniform::getNameID("osgRelief_lightModel");
    const osg::GLExtensions* ext = state.get<osg::GLExtensions>();
    if (!ext || !ext->glUniform1i) return;
    int mask = 0;
    for (int i = 0; i < 8; ++i)
        if (state.getLastAppliedMode(GLenum(GL_LIGHT0 + i))) mask |= 1 << i;
    const auto* lm = dynamic_cast<const osg::LightModel*>(state.getLastAppliedAttribute(osg::StateAttribute::LIGHTMODEL));
    const int model = lm ? (lm->getTwoSided() ? 1 : 0) | (lm->getLocalViewer() ? 2 : 0) |
            (lm->getColorControl() == osg::LightModel::SEPARATE_SPECULAR_COLOR ? 4 : 0)
                         : 0;
    const int values[3] = {mask, state.getLastAppliedMode(GL_LIGHTING) ? 1 : 0, model};
    const unsigned ids[3] = {maskId, lightingId, modelId};
    for (int k = 0; k < 3; ++k)
    {
        const GLint location = pcp.getUniformLocation(ids[k]);
        if (location >= 0) ext->glUniform1i(location, values[k]);
    }
    // The material in force, for the parts of the mesh that set none (OSG's global default has
    // ambient and diffuse follow the vertex colour); OpenGL's own where nothing applied one.
    static const unsigned materialId = osg::Uniform::getNameID("osgRelief_stateMaterial");
    const GLint location = pcp.getUniformLocation(materialId);
    if (location >= 0 && ext->glUniform4fv)
    {
        static const osg::ref_ptr<osg::Material> glDefault = new osg::Material;
        const auto* applied = dynamic_cast<const osg::Material*>(state.getLastAppliedAttribute(osg::StateAttribute::MATERIAL));
        const osg::Material& m = applied ? *applied : *glDefault;
        int mode = 0;
        switch (m.getColorMode())
        {
        case osg::Material::AMBIENT: mode = 1; break;
        case osg::Material::DIFFUSE: mode = 2; break;
        case osg::Material::SPECULAR: mode = 3; break;
        case osg::Material::EMISSION: mode = 4; break;
        case osg::Material::AMBIENT_AND_DIFFUSE: mode = 5; break;
        default: break;
        }
        float data[36] = {1.0f, float(mode), 0.0f, 0.0f};
        const osg::Material::Face faces[2] = {osg::Material::FRONT, osg::Material::BACK};
        for (int f = 0; f < 2; ++f)
        {
            float* q = data + 4 + 16 * f;
            const osg::Vec4 terms[4] = {m.getEmission(faces[f]), m.getAmbient(faces[f]), m.getDiffuse(faces[f]), m.getSpecular(faces[f])};
            for (int t = 0; t < 4; ++t)
                for (int k = 0; k < 4; ++k) q[4 * t + k] = terms[t][k];
            q[15] = m.getShininess(faces[f]);
        }
        ext->glUniform4fv(location, 9, data);
    }
}

// Draws a proxy only when the relief program linked: otherwise OSG would draw the proxy with
// fixed function, a solid box. The first failure is logged with the GLSL log.
class DrawIfLinked : public osg::Drawable::DrawCallback
{
public:
    explicit DrawIfLinked(std::shared_ptr<std::atomic<unsigned>> failures) : _failures(std::move(failures)) {}

    void drawImplementation(osg::RenderInfo& info, const osg::Drawable* drawable) const override
    {
        const osg::Program::PerContextProgram* pcp = info.getState()->getLastAppliedProgramObject();
        if (pcp && pcp->isLinked())
        {
            setLightingState(*info.getState(), *pcp);
            drawable->drawImplementation(info);
            return;
        }
        if (_failures->fetch_add(1) == 0)
        {
            std::string log;
            if (pcp) pcp->getInfoLog(log);
            OSG_WARN << "osgRelief::ReliefImposter: the relief shader did not " << (pcp ? "link" : "compile")
                     << "; its views are not drawn (a ReliefLOD draws its mesh instead)" << (log.empty() ? std::string(".") : ":\n" + log)
                     << std::endl;
        }
    }

private:
    std::shared_ptr<std::atomic<unsigned>> _failures;
};

// The relief program for the shaders osgDB finds now: one osg::Program per pair of sources, shared
// by every imposter (as osgText shares its own). OSG compiles and links it once per define set
// and context, so imposters with different methods and layouts still share the object; an
// override on the data path gives a program of its own. Released when no imposter uses it.
osg::ref_ptr<osg::Program> sharedProgram(const osgDB::Options* options)
{
    static std::mutex* mutex = new std::mutex;
    static auto* programs = new std::map<std::string, osg::observer_ptr<osg::Program>>;
    // Held while reading the shaders too: osgDB's plugin lookup is not safe from several threads
    // at once (osgGetVersion's static buffer; ThreadSanitizer saw it under the city's parallel
    // set-up), and the imposters built together then read them one at a time.
    std::lock_guard<std::mutex> lock(*mutex);
    const std::string vert = shaderSource("relief.vert", options), frag = shaderSource("relief.frag", options);
    for (auto it = programs->begin(); it != programs->end();) it = it->second.valid() ? std::next(it) : programs->erase(it);
    osg::observer_ptr<osg::Program>& slot = (*programs)[vert + '\0' + frag];
    osg::ref_ptr<osg::Program> program;
    if (slot.lock(program)) return program;
    program = new osg::Program;
    program->setName("osgRelief_relief");
    program->addShader(new osg::Shader(osg::Shader::VERTEX, vert));
    program->addShader(new osg::Shader(osg::Shader::FRAGMENT, frag));
    slot = program;
    return program;
}

// Convex polytope as faces (each a convex polygon, any winding) clipped by half-spaces.
using Polygon = std::vector<glm::dvec3>;

void clipPolytope(std::vector<Polygon>& faces, const glm::dvec3& n, double d)
{
    // Keep n.x <= d. Each face is clipped (Sutherland-Hodgman); the cut points close a new face.
    std::vector<Polygon> out;
    Polygon cap;
    for (const Polygon& f : faces)
    {
        Polygon kept;
        for (std::size_t i = 0; i < f.size(); ++i)
        {
            const glm::dvec3 &a = f[i], &b = f[(i + 1) % f.size()];
            const double da = glm::dot(n, a) - d, db = glm::dot(n, b) - d;
            if (da <= 0.0) kept.push_back(a);
            if ((da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0))
            {
                const glm::dvec3 p = a + (b - a) * (da / (da - db));
                kept.push_back(p);
                cap.push_back(p);
            }
        }
        if (kept.size() >= 3) out.push_back(kept);
    }
    if (cap.size() >= 3)
    {
        // Order the cap's points around their centroid in the plane.
        glm::dvec3 c(0.0);
        for (const glm::dvec3& p : cap) c += p;
        c /= double(cap.size());
        const glm::dvec3 e1 = glm::normalize(glm::length(cap[0] - c) > 0.0 ? cap[0] - c : glm::dvec3(1, 0, 0));
        const glm::dvec3 e2 = glm::cross(n, e1);
        std::sort(cap.begin(), cap.end(), [&](const glm::dvec3& p, const glm::dvec3& q) {
            return std::atan2(glm::dot(p - c, e2), glm::dot(p - c, e1)) < std::atan2(glm::dot(q - c, e2), glm::dot(q - c, e1));
        });
        Polygon unique;
        for (const glm::dvec3& p : cap)
            if (unique.empty() || glm::length(p - unique.back()) > 1e-12 * (1.0 + glm::length(p))) unique.push_back(p);
        if (unique.size() >= 3) out.push_back(unique);
    }
    faces = std::move(out);
}

// The proxy: the view's volume (the unit cube of normalized coordinates, less the inset) in local
// space, clipped to the object's bounds (paper section 4.1: a frustum larger than the object
// would otherwise rasterize fragments whose rays cannot hit). Faces wound outward.
osg::ref_ptr<osg::Geometry> proxy(const ReliefView& v, const glm::dvec3& boundsMin, const glm::dvec3& boundsMax)
{
    const glm::dmat4 toLocal = glm::inverse(v.worldToNormalized);
    glm::dvec3 corner[8];
    for (int k = 0; k < 8; ++k)
    {
        const double lo = v.inset, hi = 1.0 - v.inset;
        const glm::dvec4 h = toLocal * glm::dvec4(k & 1 ? hi : lo, (k >> 1) & 1 ? hi : lo, (k >> 2) & 1, 1.0);
        corner[k] = glm::dvec3(h) / h.w;
    }
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    std::vector<Polygon> faces;
    for (const auto& q : quads) faces.push_back({corner[q[0]], corner[q[1]], corner[q[2]], corner[q[3]]});
    // A little beyond the bounds, so surfaces lying on them stay inside. The cube views keep 1% of
    // the diagonal: their far faces lie just outside the bounds, and cutting them a hair inside
    // left slivers that drew wrong images.
    const glm::dvec3 extent = boundsMax - boundsMin;
    if (extent.x >= 0.0 && extent.y >= 0.0 && extent.z >= 0.0)
    {
        const double pad = (v.inset > 0.0 ? 1e-2 : 1e-4) * std::max(1e-12, glm::length(extent));
        for (int a = 0; a < 3; ++a)
        {
            glm::dvec3 n(0.0);
            n[a] = 1.0;
            clipPolytope(faces, n, boundsMax[a] + pad);
            clipPolytope(faces, -n, -(boundsMin[a] - pad));
        }
    }
    glm::dvec3 centre(0.0);
    std::size_t count = 0;
    for (const Polygon& f : faces)
        for (const glm::dvec3& p : f)
        {
            centre += p;
            ++count;
        }
    if (count) centre /= double(count);
    osg::ref_ptr<osg::Vec3Array> vertices = new osg::Vec3Array;
    for (const Polygon& f : faces)
    {
        // Newell's normal: right even when a clip left collinear points at the polygon's start.
        glm::dvec3 normal(0.0);
        for (std::size_t i = 0; i < f.size(); ++i) normal += glm::cross(f[i], f[(i + 1) % f.size()]);
        const bool flip = glm::dot(normal, f[0] - centre) < 0.0;
        for (std::size_t i = 1; i + 1 < f.size(); ++i)
            for (const glm::dvec3& p : {f[0], flip ? f[i + 1] : f[i], flip ? f[i] : f[i + 1]})
                vertices->push_back(osg::Vec3(float(p.x), float(p.y), float(p.z)));
    }
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setVertexArray(vertices.get());
    g->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 0, GLsizei(vertices->size())));
    g->setUseDisplayList(false);
    g->setUseVertexBufferObjects(true);
    return g;
}

}

ReliefImposter::ReliefImposter() = default;

ReliefImposter::ReliefImposter(const ReliefImposter& other, const osg::CopyOp& copyop)
    : osg::Group(other, copyop), _asset(other._asset), _method(other._method), _clampZeroRadius(other._clampZeroRadius),
      _outputHit(other._outputHit), _outputView(other._outputView), _outputIterations(other._outputIterations),
      _exactDepth(other._exactDepth), _selfShadow(other._selfShadow), _crossFade(other._crossFade), _shaderFailures(other._shaderFailures),
      _lights(other._lights)
{
    // The failure count is shared with the original: a shallow copy draws the original's
    // drawables (their callbacks count into it) with the same program, so both fail together
    // and a ReliefLOD over the copy falls back to the mesh as it would over the original.
    // The settings live in the top state set (defines, uniforms): a copy gets its own, so that
    // setting one does not change the other; textures and the program stay shared.
    if (getStateSet()) setStateSet(new osg::StateSet(*getStateSet(), osg::CopyOp::DEEP_COPY_UNIFORMS));
}

ReliefImposter::~ReliefImposter() = default;

namespace {

// Whether a depth hull's views can be drawn as one: orthographic, of one size, with the same
// parts and a surface each.
bool hullViewsAgree(const ReliefAsset& asset)
{
    for (const ReliefView& v : asset.views)
        if (v.kind != ReliefProjection::Kind::Orthographic || v.heights.width() != asset.views[0].heights.width() ||
            v.heights.height() != asset.views[0].heights.height() || v.colorWidth != asset.views[0].colorWidth ||
            v.colorHeight != asset.views[0].colorHeight || v.normals.empty() != asset.views[0].normals.empty() ||
            v.colorRGBA.empty() != asset.views[0].colorRGBA.empty() ||
            v.surface.size() != std::size_t(normalWidth(v)) * normalHeight(v) || normalWidth(v) != normalWidth(asset.views[0]) ||
            normalHeight(v) != normalHeight(asset.views[0]) || v.vertexColorIndex.empty() != asset.views[0].vertexColorIndex.empty() ||
            v.materialIndex.empty() != asset.views[0].materialIndex.empty() || v.carve.empty() != asset.views[0].carve.empty() ||
            (!v.carve.empty() && v.carve.size() != v.heights.size()) || v.cover.empty() != asset.views[0].cover.empty() ||
            (!v.cover.empty() && (v.cover.size() != v.heights.size() || v.carve.empty())))
            return false;
    return true;
}

// The texture layers of a drawable's views (one per view), as the shader reads them.
struct ViewLayers
{
    std::vector<osg::ref_ptr<osg::Image>> heights, radii, pyramids, normals, colors, vcolors, surfaces, carves, covers, vertexNormals;
    std::vector<float> carveSteps; ///< each carved view's carve step (relief.frag's osgRelief_carveStep)
    osg::ref_ptr<osg::Uniform> rows = new osg::Uniform(osg::Uniform::INT, "osgRelief_levelRow", detail::kPyramidLevelCap);
    int levels = 1;
    bool perVertexColor = false; ///< vertex colours in any view: every view's vertex-colour layer is RGBA8
};

ViewLayers viewLayers(const ReliefAsset& asset, const std::vector<std::size_t>& group, bool hull)
{
    ViewLayers out;
    const ReliefView& first = asset.views[group.front()];
    const int W = first.heights.width(), H = first.heights.height();
    out.perVertexColor = std::any_of(group.begin(), group.end(), [&](std::size_t k) { return !asset.views[k].vertexColorIndex.empty(); });
    const bool anyVertexNormals = std::any_of(group.begin(), group.end(), [&](std::size_t k) {
        return !asset.views[k].vertexNormals.empty() && !asset.views[k].normals.empty() && !asset.materials.empty();
    });
    for (std::size_t k : group)
    {
        const ReliefView& view = asset.views[k];
        // The heights as drawn: 16-bit, rounded up as the file stores them; the pyramid is
        // built from these, so that its maxima bound exactly what the rays meet.
        const std::vector<std::uint16_t> h16 = unorm16(view.heights.data(), true);
        out.heights.push_back(unorm16Image(W, H, h16));
        // (Data a view does not have costs one texel.)
        out.radii.push_back(view.radius.empty() ? floatImage(1, 1, {}) : floatImage(W, H, packedRadius(view)));
        // Maxmip: the pyramid's levels 1 up stacked in one column (the same layout for every
        // view of one size); level 0, the max of each cell's four corners, is read from the
        // heights themselves (relief.frag's pyramidMax), which saves two thirds of the atlas.
        Heightfield drawn(W, H);
        for (std::size_t t = 0; t < h16.size(); ++t) drawn.data()[t] = float(h16[t]) / 65535.0f;
        const MinMaxPyramid pyramid(drawn);
        const int used = std::min(pyramid.levels(), detail::kPyramidLevelCap);
        const int width = used > 1 ? pyramid.nodesX(1) : 1;
        int column = 0;
        std::vector<int> y0(static_cast<std::size_t>(used), 0);
        for (int l = 1; l < used; column += pyramid.nodesY(l), ++l) y0[std::size_t(l)] = column;
        const int height = std::max(1, column);
        for (int l = 0; l < used; ++l) out.rows->setElement(unsigned(l), y0[std::size_t(l)]);
        std::vector<std::uint16_t> atlas(std::size_t(width) * height, 0);
        for (int l = 1; l < used; ++l)
            for (int j = 0; j < pyramid.nodesY(l); ++j)
                for (int i = 0; i < pyramid.nodesX(l); ++i)
                    atlas[std::size_t(j + y0[std::size_t(l)]) * width + i] = std::uint16_t(std::lround(double(pyramid.maxAt(l, i, j)) * 65535.0));
        out.pyramids.push_back(unorm16Image(width, height, atlas));
        out.levels = used;
        out.normals.push_back(normalImage(view));
        out.colors.push_back(rgbaImage(view.colorWidth, view.colorHeight, view.colorRGBA, 204));
        if (!view.vertexColorIndex.empty()) out.vcolors.push_back(rgbaImage(view.colorWidth, view.colorHeight, view.vertexColorIndex, 0));
        else if (!view.materialIndex.empty() && view.materialIndex.size() * 4 == view.colorRGBA.size() && out.perVertexColor)
        {
            // Material indices beside views with vertex colours: white vertex colour
            // (premultiplied by the colour's coverage), the index in alpha, as theirs.
            std::vector<std::uint8_t> expanded(view.colorRGBA.size());
            for (std::size_t t = 0; t < view.materialIndex.size(); ++t)
            {
                for (int k = 0; k < 3; ++k) expanded[4 * t + k] = view.colorRGBA[4 * t + 3];
                expanded[4 * t + 3] = view.materialIndex[t];
            }
            out.vcolors.push_back(rgbaImage(view.colorWidth, view.colorHeight, expanded, 0));
        }
        else if (!view.materialIndex.empty() && view.materialIndex.size() * 4 == view.colorRGBA.size())
        {
            // Material indices alone: R8, fetched at their texel (a quarter of RGBA8 and no
            // mipmaps; the shader reads red where there is no per-vertex colour).
            out.vcolors.push_back(r8Image(view.colorWidth, view.colorHeight, view.materialIndex));
        }
        else out.vcolors.push_back(rgbaImage(1, 1, {}, 0));
        if (anyVertexNormals)
        {
            // The vertex normals: two RGBA8 texels per colour texel (the three normals' octahedral
            // components, then the two weights), fetched at their texel; a view without them
            // says "none" everywhere (weights 255, 255).
            const int cw = std::max(1, first.colorWidth), ch = std::max(1, first.colorHeight);
            osg::ref_ptr<osg::Image> image = new osg::Image;
            image->allocateImage(2 * cw, ch, 1, GL_RGBA, GL_UNSIGNED_BYTE);
            image->setInternalTextureFormat(GL_RGBA8);
            if (view.vertexNormals.size() == std::size_t(cw) * ch * 8 && view.colorWidth == cw && view.colorHeight == ch)
                std::copy(view.vertexNormals.begin(), view.vertexNormals.end(), image->data());
            else
                for (std::size_t t = 0; t < std::size_t(cw) * ch; ++t)
                {
                    std::fill(image->data() + 8 * t, image->data() + 8 * t + 6, std::uint8_t(128));
                    image->data()[8 * t + 6] = image->data()[8 * t + 7] = 255;
                }
            out.vertexNormals.push_back(image);
        }
        if (hull) out.surfaces.push_back(unorm16Image(normalWidth(view), normalHeight(view), unorm16(view.surface, false)));
        if (hull && !view.carve.empty())
        {
            // The carve: R8 as stored, fetched at its texel.
            out.carves.push_back(r8Image(W, H, view.carve));
            out.carveSteps.push_back(float(detail::carveStep(view.projection(), W)));
        }
        if (hull && !view.cover.empty())
        {
            // The cover: each texel's 16 bits as RG8 (low byte red), fetched at its texel.
            osg::ref_ptr<osg::Image> image = new osg::Image;
            image->allocateImage(W, H, 1, GL_RG, GL_UNSIGNED_BYTE);
            image->setInternalTextureFormat(GL_RG8);
            for (std::size_t t = 0; t < view.cover.size(); ++t)
            {
                image->data()[2 * t] = std::uint8_t(view.cover[t] & 0xffu);
                image->data()[2 * t + 1] = std::uint8_t(view.cover[t] >> 8);
            }
            out.covers.push_back(image);
        }
    }
    return out;
}

}

bool ReliefImposter::setAsset(const ReliefAsset& asset, const osgDB::Options* options, std::string& error)
{
    if (asset.views.empty())
    {
        error = "osgRelief::ReliefImposter: the asset has no views";
        return false;
    }
    // A partition is drawn as a hull is (one drawable, the views as layers, each hit coloured by
    // the view that sees it most head-on); only its cast differs (relief.frag, hullCast).
    const bool partition = asset.combine == ReliefAsset::Combine::Partition;
    const bool hull = asset.combine == ReliefAsset::Combine::Intersection || partition;
    if (const std::string bad = partitionProblem(asset); !bad.empty())
    {
        error = "osgRelief::ReliefImposter: " + bad;
        return false;
    }
    // Some part's culled side (ReliefMaterial::hidden): a hull looks through it.
    const bool someHidden = std::any_of(asset.materials.begin(), asset.materials.end(), [](const ReliefMaterial& m) { return m.hidden; });
    if (hull && !hullViewsAgree(asset))
    {
        error = "osgRelief::ReliefImposter: a depth hull's views must be orthographic, of one size, with the same parts and a surface each";
        return false;
    }
    const std::size_t hullViews = asset.ownViewCount();
    if (hull && hullViews > 18)
    {
        error = "osgRelief::ReliefImposter: a depth hull of " + std::to_string(hullViews) + " views, more than 18 (the baker makes at most 18)";
        return false;
    }
    if (const std::string bad = seeThroughViewsProblem(asset); !bad.empty())
    {
        error = "osgRelief::ReliefImposter: " + bad;
        return false;
    }
    removeChildren(0, getNumChildren());
    _asset = std::make_shared<ReliefAsset>(asset);
    osg::StateSet* shared = getOrCreateStateSet();
    shared->setAttributeAndModes(sharedProgram(options).get());
    shared->setAttributeAndModes(new osg::CullFace(osg::CullFace::BACK));
    // The materials, for every view (version 1 assets have none: the albedo path).
    shared->setTextureAttribute(7, materialTexture(_asset->materials).get());
    shared->addUniform(new osg::Uniform("osgRelief_materials", 7));
    // Until the draw callback sets them from the state: osgviewer's default lighting.
    shared->addUniform(new osg::Uniform("osgRelief_lightMask", 1));
    shared->addUniform(new osg::Uniform("osgRelief_lighting", 1));
    shared->addUniform(new osg::Uniform("osgRelief_lightModel", 0));
    // For a view whose volume holds the eye: back faces, exact depth.
    osg::ref_ptr<osg::StateSet> inside = new osg::StateSet;
    inside->setAttributeAndModes(new osg::CullFace(osg::CullFace::FRONT), osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
    inside->setDefine("OSGRELIEF_EXACT_DEPTH", osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);
    inside->setDefine("OSGRELIEF_FROM_EYE", osg::StateAttribute::ON | osg::StateAttribute::OVERRIDE);

    // Float precision: the views are drawn relative to the bounds' centre, under a transform
    // that OSG composes into the model-view matrix in double, so an asset 10^6 from the origin
    // keeps its detail.
    const glm::dvec3 centre = 0.5 * (_asset->boundsMin + _asset->boundsMax);
    const glm::dmat4 fromCentred = glm::translate(glm::dmat4(1.0), centre);
    osg::ref_ptr<osg::MatrixTransform> centred = new osg::MatrixTransform(osg::Matrixd::translate(centre.x, centre.y, centre.z));
    centred->setName("osgRelief centred views");
    // The mesh's own lights: applied in cull where the imposter is (traverse), and on for its
    // views, as the mesh's state had them on for the mesh.
    _lights.clear();
    for (const ReliefLight& l : _asset->lights)
    {
        osg::ref_ptr<osg::Light> light = new osg::Light(l.number);
        light->setAmbient(osg::Vec4(l.ambient.x, l.ambient.y, l.ambient.z, l.ambient.w));
        light->setDiffuse(osg::Vec4(l.diffuse.x, l.diffuse.y, l.diffuse.z, l.diffuse.w));
        light->setSpecular(osg::Vec4(l.specular.x, l.specular.y, l.specular.z, l.specular.w));
        light->setPosition(osg::Vec4(float(l.position.x), float(l.position.y), float(l.position.z), float(l.position.w)));
        light->setDirection(osg::Vec3(l.direction.x, l.direction.y, l.direction.z));
        light->setConstantAttenuation(l.constantAttenuation);
        light->setLinearAttenuation(l.linearAttenuation);
        light->setQuadraticAttenuation(l.quadraticAttenuation);
        light->setSpotExponent(l.spotExponent);
        light->setSpotCutoff(l.spotCutoff);
        osg::ref_ptr<osg::LightSource> source = new osg::LightSource;
        source->setName("osgRelief: the mesh's GL_LIGHT" + std::to_string(l.number));
        source->setLight(light.get());
        _lights.push_back(source);
        centred->getOrCreateStateSet()->setMode(GL_LIGHT0 + GLenum(l.number), osg::StateAttribute::ON);
    }
    // One drawable per view; a depth hull is one drawable for all of its views.
    std::vector<std::vector<std::size_t>> drawables;
    if (hull)
    {
        drawables.emplace_back();
        for (std::size_t k = 0; k < _asset->views.size(); ++k) drawables.back().push_back(k);
    }
    else
        for (std::size_t k = 0; k < _asset->views.size(); ++k) drawables.push_back({k});
    for (const std::vector<std::size_t>& group : drawables)
    {
        const ReliefView& first = _asset->views[group.front()];
        ReliefView v; // the first view's maps, in centred coordinates (the heavy data is not needed here)
        v.kind = first.kind;
        v.inset = first.inset;
        v.worldToNormalized = first.worldToNormalized * fromCentred;
        osg::ref_ptr<osg::Geode> geode = new osg::Geode;
        osg::ref_ptr<osg::Geometry> box = proxy(v, _asset->boundsMin - centre, _asset->boundsMax - centre);
        box->setDrawCallback(new DrawIfLinked(_shaderFailures));
        geode->addDrawable(box.get());
        osg::StateSet* ss = geode->getOrCreateStateSet();
        ViewLayers layers = viewLayers(*_asset, group, hull);
        const bool perVertexColor = layers.perVertexColor;
        ss->setTextureAttribute(0, layered(layers.heights, false, false).get());
        ss->addUniform(new osg::Uniform("osgRelief_height", 0));
        ss->setTextureAttribute(1, layered(layers.radii, false, false).get());
        ss->addUniform(new osg::Uniform("osgRelief_radius", 1));
        ss->setTextureAttribute(2, layered(layers.pyramids, false, false).get());
        ss->addUniform(new osg::Uniform("osgRelief_pyramid", 2));
        ss->addUniform(layers.rows.get());
        ss->addUniform(new osg::Uniform("osgRelief_levels", layers.levels));
        ss->setTextureAttribute(3, layered(layers.normals, true, false).get());
        ss->addUniform(new osg::Uniform("osgRelief_normals", 3));
        if (!first.normals.empty()) ss->setDefine("OSGRELIEF_NORMALS");
        // Colour is mipmapped (generated by GL): distant imposters average their colour instead
        // of aliasing. RGB is premultiplied by coverage (alpha), so averaging mixes only covered texels.
        ss->setTextureAttribute(4, layered(layers.colors, true, true).get());
        ss->addUniform(new osg::Uniform("osgRelief_color", 4));
        ss->setTextureAttribute(5, layered(layers.vcolors, perVertexColor, perVertexColor && layers.vcolors[0]->s() > 1).get());
        ss->addUniform(new osg::Uniform("osgRelief_vcolor", 5));
        if (!first.colorRGBA.empty()) ss->setDefine("OSGRELIEF_COLOR");
        if (!first.colorRGBA.empty() && !_asset->materials.empty()) ss->setDefine("OSGRELIEF_MATERIALS");
        if ((!first.vertexColorIndex.empty() || !first.materialIndex.empty()) && !_asset->materials.empty())
            ss->setDefine("OSGRELIEF_VERTEX_COLOR");
        if (perVertexColor && !_asset->materials.empty()) ss->setDefine("OSGRELIEF_PER_VERTEX_COLOR");
        if (!layers.vertexNormals.empty() && !first.colorRGBA.empty())
        {
            // Lit per vertex as the mesh is (doc/design.md, "Lit as the mesh is lit, per vertex").
            ss->setTextureAttribute(10, layered(layers.vertexNormals, false, false).get());
            ss->addUniform(new osg::Uniform("osgRelief_vertexNormals", 10));
            ss->setDefine("OSGRELIEF_VERTEX_NORMALS");
            if (_asset->zeroNormalCode) ss->setDefine("OSGRELIEF_ZERO_NORMALS");
        }
        // Without them, where the baker checked: the triangles' vertex normals agree, and a short
        // baked normal is a crease averaged in a texel, lit as its faces are (no spread).
        else if (_asset->vertexNormalsChecked) ss->setDefine("OSGRELIEF_NORMALS_AGREE");
        if (v.kind == ReliefProjection::Kind::Perspective) ss->setDefine("OSGRELIEF_PERSPECTIVE_VIEW");
        ss->addUniform(new osg::Uniform("osgRelief_inset", float(v.inset)));
        ss->addUniform(new osg::Uniform("osgRelief_toNormalized", detail::toOsgf(v.worldToNormalized)));
        ss->addUniform(new osg::Uniform("osgRelief_toLocal", detail::toOsgf(glm::inverse(v.worldToNormalized))));
        if (hull)
        {
            ss->setTextureAttribute(6, layered(layers.surfaces, false, false).get());
            ss->addUniform(new osg::Uniform("osgRelief_surface", 6));
            ss->setDefine("OSGRELIEF_HULL", std::to_string(hullViews));
            if (partition)
            {
                // The box's centre and half extents (centred coordinates), and each face's layer.
                ss->setDefine("OSGRELIEF_PARTITION");
                const glm::dvec3 c = 0.5 * (_asset->partitionMin + _asset->partitionMax) - centre,
                                 half = 0.5 * (_asset->partitionMax - _asset->partitionMin);
                ss->addUniform(new osg::Uniform("osgRelief_partitionCentre", osg::Vec3(float(c.x), float(c.y), float(c.z))));
                ss->addUniform(new osg::Uniform("osgRelief_partitionHalf", osg::Vec3(float(half.x), float(half.y), float(half.z))));
                osg::ref_ptr<osg::Uniform> faces = new osg::Uniform(osg::Uniform::INT, "osgRelief_faceLayer", 6);
                for (unsigned f = 0; f < 6; ++f) faces->setElement(f, -1);
                for (std::size_t q = 0; q < group.size(); ++q)
                {
                    std::string why;
                    const int f = partitionFace(_asset->views[group[q]], why);
                    if (f >= 0) faces->setElement(unsigned(f), int(q));
                }
                ss->addUniform(faces.get());
            }
            // The see-through views follow the hull's in every array and layer (doc/design.md,
            // "Behind glass and culled sides").
            if (_asset->seeThrough) ss->setDefine("OSGRELIEF_SEE_THROUGH_VIEWS");
            // ... of which those that look away from a ray cast the hull's own where the mesh culls
            // faces (relief.frag, castLayer).
            if (_asset->seeThrough && someHidden) ss->setDefine("OSGRELIEF_SEE_THROUGH_CULLED");
            if (!layers.carves.empty())
            {
                ss->setTextureAttribute(8, layered(layers.carves, false, false).get());
                ss->addUniform(new osg::Uniform("osgRelief_carve", 8));
                ss->setDefine("OSGRELIEF_CARVE");
                osg::ref_ptr<osg::Uniform> steps = new osg::Uniform(osg::Uniform::FLOAT, "osgRelief_carveStep", int(layers.carveSteps.size()));
                for (std::size_t q = 0; q < layers.carveSteps.size(); ++q) steps->setElement(unsigned(q), layers.carveSteps[q]);
                ss->addUniform(steps.get());
            }
            if (!layers.covers.empty())
            {
                ss->setTextureAttribute(9, layered(layers.covers, false, false).get());
                ss->addUniform(new osg::Uniform("osgRelief_cover", 9));
                ss->setDefine("OSGRELIEF_COVER");
            }
            osg::ref_ptr<osg::Uniform> toN = new osg::Uniform(osg::Uniform::FLOAT_MAT4, "osgRelief_viewToNormalized", int(group.size()));
            osg::ref_ptr<osg::Uniform> toL = new osg::Uniform(osg::Uniform::FLOAT_MAT4, "osgRelief_viewToLocal", int(group.size()));
            for (std::size_t q = 0; q < group.size(); ++q)
            {
                const glm::dmat4 m = _asset->views[group[q]].worldToNormalized * fromCentred;
                toN->setElement(unsigned(q), detail::toOsgf(m));
                toL->setElement(unsigned(q), detail::toOsgf(glm::inverse(m)));
            }
            ss->addUniform(toN.get());
            ss->addUniform(toL.get());
        }
        if (std::any_of(_asset->materials.begin(), _asset->materials.end(), [](const ReliefMaterial& m) { return m.blend; }))
        {
            // Blended parts (glass) are drawn with their alpha over what is behind, as the mesh's are.
            ss->setMode(GL_BLEND, osg::StateAttribute::ON);
            ss->setAttribute(new osg::BlendFunc(osg::BlendFunc::SRC_ALPHA, osg::BlendFunc::ONE_MINUS_SRC_ALPHA));
            ss->setRenderingHint(osg::StateSet::TRANSPARENT_BIN);
            // A hull continues past glass to what lies behind it (doc/design.md, Shading).
            if (hull) ss->setDefine("OSGRELIEF_SEE_THROUGH");
        }
        else
        {
            // Opaque imposters after the opaque meshes, nearest first: a ray cast costs far more
            // than a mesh's fragment, and the depth test can reject what lies behind before it
            // is cast (doc/design.md, "Drawing order").
            ss->setRenderBinDetails(kOpaqueImposterBin, kFrontToBackBinName);
            // ... and past the sides of surfaces the mesh culls (doc/design.md, "Culled faces");
            // the other layouts leave them out.
            if (hull && someHidden) ss->setDefine("OSGRELIEF_SEE_THROUGH");
        }
        geode->setCullCallback(new ChooseFaces(v.worldToNormalized, v.inset, box->getBoundingBox(), inside.get()));
        centred->addChild(geode.get());
    }
    addChild(centred.get());
    applySettings();
    return true;
}

std::size_t ReliefImposter::getTextureBytes() const
{
    std::size_t bytes = 0;
    std::function<void(const osg::Node*)> visit = [&](const osg::Node* n) {
        if (const osg::StateSet* ss = n->getStateSet())
            for (unsigned unit = 0; unit < ss->getTextureAttributeList().size(); ++unit)
                if (const auto* t = dynamic_cast<const osg::Texture*>(ss->getTextureAttribute(unit, osg::StateAttribute::TEXTURE)))
                    for (unsigned k = 0; k < t->getNumImages(); ++k)
                        if (const osg::Image* image = t->getImage(k)) bytes += image->getTotalSizeInBytesIncludingMipmaps();
        if (const osg::Group* g = n->asGroup())
            for (unsigned c = 0; c < g->getNumChildren(); ++c) visit(g->getChild(c));
    };
    visit(this);
    return bytes;
}

void ReliefImposter::setMethod(Method method)
{
    _method = method;
    applySettings();
}

void ReliefImposter::setClampZeroRadius(bool clamp)
{
    _clampZeroRadius = clamp;
    applySettings();
}

void ReliefImposter::setExactDepth(bool exact)
{
    _exactDepth = exact;
    applySettings();
}

void ReliefImposter::traverse(osg::NodeVisitor& nv)
{
    if (nv.getVisitorType() == osg::NodeVisitor::CULL_VISITOR)
        for (const osg::ref_ptr<osg::LightSource>& l : _lights) l->accept(nv);
    osg::Group::traverse(nv);
}

osg::BoundingSphere ReliefImposter::computeBound() const
{
    // The children's union first, so that their bounds are settled here and not lazily by
    // concurrent cull threads (see ReliefLOD::computeBound).
    const osg::BoundingSphere all = osg::Group::computeBound();
    if (!_asset) return all;
    const glm::dvec3 lo = _asset->boundsMin, hi = _asset->boundsMax;
    osg::BoundingBox box(osg::Vec3(float(lo.x), float(lo.y), float(lo.z)), osg::Vec3(float(hi.x), float(hi.y), float(hi.z)));
    return box.valid() ? osg::BoundingSphere(box) : all;
}

void ReliefImposter::setCrossFade(float fraction)
{
    _crossFade = std::clamp(std::isfinite(fraction) ? fraction : 1.0f, 0.0f, 1.0f);
    applySettings();
}

void ReliefImposter::setSelfShadow(bool shadow)
{
    _selfShadow = shadow;
    applySettings();
}

void ReliefImposter::setOutputIterations(bool iterations)
{
    _outputIterations = iterations;
    applySettings();
}

void ReliefImposter::setOutputView(bool view)
{
    _outputView = view;
    applySettings();
}

void ReliefImposter::setOutputHit(bool hit)
{
    _outputHit = hit;
    applySettings();
}

void ReliefImposter::applySettings()
{
    osg::StateSet* ss = getOrCreateStateSet();
    auto define = [ss](const char* name, bool on) {
        if (on) ss->setDefine(name);
        else ss->removeDefine(name);
    };
    ss->setDefine("OSGRELIEF_METHOD", std::to_string(int(_method)));
    if (_method == Method::Robust && _asset && !_warnedNoRadii &&
        std::any_of(_asset->views.begin(), _asset->views.end(), [](const ReliefView& v) { return v.radius.empty(); }))
    {
        _warnedNoRadii = true;
        OSG_WARN << "osgRelief::ReliefImposter \"" << getName() << "\": robust asked for, but the asset holds no safety radii "
                 << "(baked without robust); it draws correctly, one texel per step, at many times the cost. Bake with "
                 << "robust among the methods (osgreliefbake --methods robust) for its radii." << std::endl;
    }
    define("OSGRELIEF_OUTPUT_HIT", _outputHit);
    define("OSGRELIEF_OUTPUT_VIEW", _outputView);
    define("OSGRELIEF_OUTPUT_ITERATIONS", _outputIterations);
    define("OSGRELIEF_CROSSFADE", _crossFade < 1.0f);
    define("OSGRELIEF_SELF_SHADOW", _selfShadow);
    define("OSGRELIEF_EXACT_DEPTH", _exactDepth);
    ss->getOrCreateUniform("osgRelief_fade", osg::Uniform::FLOAT)->set(_crossFade);
    // A placement above may recolour the shared imposter by overriding this one.
    if (!ss->getUniform("osgRelief_tint")) ss->addUniform(new osg::Uniform("osgRelief_tint", osg::Vec4(1, 1, 1, 1)));
    const BinaryParams bp;
    ss->getOrCreateUniform("osgRelief_linearSteps", osg::Uniform::INT)->set(bp.linearSteps);
    ss->getOrCreateUniform("osgRelief_binarySteps", osg::Uniform::INT)->set(bp.binarySteps);
    ss->getOrCreateUniform("osgRelief_clampZeroRadius", osg::Uniform::BOOL)->set(_clampZeroRadius);
}

}
