#include "BakeScene.h"
#include "GlmOsg.h"
#include <osgRelief/ShaderSource>

#include <osg/AlphaFunc>
#include <osg/CullFace>
#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Material>
#include <osg/NodeVisitor>
#include <osg/TexEnv>
#include <osg/Texture>
#include <osg/TriangleIndexFunctor>

#include <algorithm>
#include <functional>
#include <regex>
#include <cmath>

namespace osgRelief {
namespace detail {

namespace {

// Texture units above 0 whose textures the bake multiplies in (fixed function's MODULATE).
constexpr unsigned kBakeExtraUnits = 3;

// On the copy: geometries with NaN or infinite vertices keep only their finite triangles (OSG
// would cull the whole geometry, its bound being NaN); the bad vertices take the value of a good
// one so the bound stays finite.
struct CollectFiniteTriangles
{
    const osg::Vec3Array* v = nullptr;
    std::vector<unsigned>* out = nullptr;
    static bool finite(const osg::Vec3& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }
    void operator()(unsigned a, unsigned b, unsigned c)
    {
        if (a >= v->size() || b >= v->size() || c >= v->size()) return;
        if (finite((*v)[a]) && finite((*v)[b]) && finite((*v)[c])) out->insert(out->end(), {a, b, c});
    }
};

class DropNonFiniteTriangles : public osg::NodeVisitor
{
public:
    DropNonFiniteTriangles() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    void apply(osg::Geometry& g) override
    {
        const osg::Vec3Array* v = dynamic_cast<const osg::Vec3Array*>(g.getVertexArray());
        if (!v) return;
        const osg::Vec3* good = nullptr;
        bool bad = false;
        for (const osg::Vec3& p : *v)
        {
            if (CollectFiniteTriangles::finite(p))
            {
                if (!good) good = &p;
            }
            else bad = true;
        }
        if (!bad) return;
        std::vector<unsigned> kept;
        osg::TriangleIndexFunctor<CollectFiniteTriangles> f;
        f.v = v;
        f.out = &kept;
        g.accept(f);
        osg::ref_ptr<osg::Vec3Array> fixed = new osg::Vec3Array(*v);
        for (osg::Vec3& p : *fixed)
            if (!CollectFiniteTriangles::finite(p)) p = good ? *good : osg::Vec3();
        g.setVertexArray(fixed.get());
        g.removePrimitiveSet(0, g.getNumPrimitiveSets());
        if (!kept.empty()) g.addPrimitiveSet(new osg::DrawElementsUInt(GL_TRIANGLES, kept.begin(), kept.end()));
        g.dirtyBound();
    }
};

// A copy of the tagged scene for one of the extra passes: the nodes and drawables copied, the
// state sets and arrays shared; `keep` rewrites each geometry's primitive sets for the pass and
// says whether it stays (drawables that are not geometries are left out). Null when nothing stays.
osg::ref_ptr<osg::Node> passCopy(osg::Node* graph, const std::function<bool(osg::Geometry&)>& keep)
{
    class Filter : public osg::NodeVisitor
    {
    public:
        explicit Filter(const std::function<bool(osg::Geometry&)>& keep) : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN), _keep(keep) {}
        bool any = false;
        // Geodes and groups alike: OSG 3.6 lets a drawable be any group's child.
        void apply(osg::Group& group) override
        {
            for (unsigned k = group.getNumChildren(); k-- > 0;)
            {
                osg::Node* child = group.getChild(k);
                if (!child->asDrawable()) continue;
                osg::Geometry* g = child->asGeometry();
                if (g && _keep(*g)) any = true;
                else group.removeChild(k, 1);
            }
            traverse(group);
        }

    private:
        const std::function<bool(osg::Geometry&)>& _keep;
    };
    osg::ref_ptr<osg::Node> copy = static_cast<osg::Node*>(graph->clone(osg::CopyOp::DEEP_COPY_NODES | osg::CopyOp::DEEP_COPY_DRAWABLES));
    Filter filter(keep);
    copy->accept(filter);
    return filter.any ? copy : nullptr;
}

bool lineMode(GLenum mode) { return mode == GL_LINES || mode == GL_LINE_STRIP || mode == GL_LINE_LOOP; }

// The points pass's copy of what draws lines: their vertices as points. The polygon mode that
// draws the other parts' corners as points does nothing to lines, and a line seen end-on (an
// antenna from above) gives no fragment at all; its ends as points do.
bool lineEnds(osg::Geometry& g)
{
    osg::Geometry::PrimitiveSetList ends;
    for (unsigned p = 0; p < g.getNumPrimitiveSets(); ++p)
    {
        if (!lineMode(g.getPrimitiveSet(p)->getMode())) continue;
        osg::ref_ptr<osg::PrimitiveSet> e = static_cast<osg::PrimitiveSet*>(g.getPrimitiveSet(p)->clone(osg::CopyOp::DEEP_COPY_ALL));
        e->setMode(GL_POINTS);
        ends.push_back(e);
    }
    g.setPrimitiveSetList(ends);
    return !ends.empty();
}

// A geometry's polygons as one list of triangles, split as GL splits them (from the first corner),
// without its lines and points: what the passes through a geometry stage draw (it takes
// triangles). False when none is left.
bool asTriangles(osg::Geometry& g)
{
    std::vector<unsigned> triangles;
    osg::TriangleIndexFunctor<CollectFiniteTriangles> f;
    f.v = dynamic_cast<const osg::Vec3Array*>(g.getVertexArray());
    if (!f.v) return false;
    f.out = &triangles;
    g.accept(f);
    g.removePrimitiveSet(0, g.getNumPrimitiveSets());
    if (triangles.empty()) return false;
    g.addPrimitiveSet(new osg::DrawElementsUInt(GL_TRIANGLES, triangles.begin(), triangles.end()));
    return true;
}

// The thin pass's copy (bake_thin.geom): the cut-out geometries alone (tagged osgRelief_cutOut),
// as triangles (the lines-and-points pass draws their lines and points).
bool cutOutTriangles(osg::Geometry& g)
{
    const osg::Uniform* tag = g.getStateSet() ? g.getStateSet()->getUniform("osgRelief_cutOut") : nullptr;
    bool cutOut = false;
    if (!tag || !tag->get(cutOut) || !cutOut) return false;
    return asTriangles(g);
}

// The vertex-normal pass's copies (BakeScene::triangleGraph, lineGraph): every geometry as
// triangles (bake_vertex.geom), and its lines and points alone.
bool linesAndPoints(osg::Geometry& g)
{
    osg::Geometry::PrimitiveSetList kept;
    for (unsigned p = 0; p < g.getNumPrimitiveSets(); ++p)
        if (lineMode(g.getPrimitiveSet(p)->getMode()) || g.getPrimitiveSet(p)->getMode() == GL_POINTS) kept.push_back(g.getPrimitiveSet(p));
    g.setPrimitiveSetList(kept);
    return !kept.empty();
}

// Whether some triangle of the scene has vertex normals that differ by more than about 2.5
// degrees (or in length): per-vertex lighting then differs from lighting the interpolated normal.
class VertexNormalsDiffer : public osg::NodeVisitor
{
public:
    VertexNormalsDiffer() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    bool found = false;
    void apply(osg::Geometry& g) override
    {
        if (found) return;
        const osg::Vec3Array* n = dynamic_cast<const osg::Vec3Array*>(g.getNormalArray());
        const osg::Vec3Array* v = dynamic_cast<const osg::Vec3Array*>(g.getVertexArray());
        if (!n || !v || n->getBinding() != osg::Array::BIND_PER_VERTEX || n->size() < v->size()) return;
        std::vector<unsigned> triangles;
        osg::TriangleIndexFunctor<CollectFiniteTriangles> f;
        f.v = v;
        f.out = &triangles;
        g.accept(f);
        for (std::size_t t = 0; t + 2 < triangles.size() && !found; t += 3)
        {
            const osg::Vec3& a = (*n)[triangles[t]];
            for (int k = 1; k < 3 && !found; ++k)
            {
                const osg::Vec3& b = (*n)[triangles[t + k]];
                const float la = a.length(), lb = b.length();
                found = !(la > 0.0f && lb > 0.0f) || std::fabs(la - lb) > 0.01f * la || (a * b) < 0.999f * la * lb;
            }
        }
    }
};

// What OSG's State would have in force for a drawable: the state sets from the root down, where
// a value marked OVERRIDE keeps its place against those below it unless they are PROTECTED.
class ResolvedState
{
public:
    explicit ResolvedState(const std::vector<const osg::StateSet*>& stack) : _stack(stack) {}

    const osg::StateAttribute* attribute(osg::StateAttribute::Type type) const
    {
        const osg::StateAttribute* found = nullptr;
        unsigned value = 0;
        for (const osg::StateSet* s : _stack)
            if (const osg::StateSet::RefAttributePair* p = s->getAttributePair(type))
                if (!(value & osg::StateAttribute::OVERRIDE) || (p->second & osg::StateAttribute::PROTECTED))
                {
                    found = p->first.get();
                    value = p->second;
                }
        return found;
    }
    const osg::StateAttribute* textureAttribute(unsigned unit, osg::StateAttribute::Type type) const
    {
        const osg::StateAttribute* found = nullptr;
        unsigned value = 0;
        for (const osg::StateSet* s : _stack)
            if (const osg::StateSet::RefAttributePair* p = s->getTextureAttributePair(unit, type))
                if (!(value & osg::StateAttribute::OVERRIDE) || (p->second & osg::StateAttribute::PROTECTED))
                {
                    found = p->first.get();
                    value = p->second;
                }
        return found;
    }
    /** 1 on, 0 off, -1 not set by the mesh. */
    int mode(osg::StateAttribute::GLMode mode) const
    {
        return resolve([&](const osg::StateSet* s) { return s->getModeList(); }, mode);
    }
    int textureMode(unsigned unit, osg::StateAttribute::GLMode mode) const
    {
        return resolve(
            [&](const osg::StateSet* s) {
                const osg::StateSet::TextureModeList& l = s->getTextureModeList();
                return unit < l.size() ? l[unit] : osg::StateSet::ModeList();
            },
            mode);
    }

private:
    template <class F> int resolve(F modes, osg::StateAttribute::GLMode mode) const
    {
        int on = -1;
        unsigned value = 0;
        for (const osg::StateSet* s : _stack)
        {
            const osg::StateSet::ModeList l = modes(s);
            auto it = l.find(mode);
            if (it == l.end() || (it->second & osg::StateAttribute::INHERIT)) continue;
            if (!(value & osg::StateAttribute::OVERRIDE) || (it->second & osg::StateAttribute::PROTECTED))
            {
                on = (it->second & osg::StateAttribute::ON) ? 1 : 0;
                value = it->second;
            }
        }
        return on;
    }
    const std::vector<const osg::StateSet*>& _stack;
};

// Tags each drawable with what the bake shader needs to draw it as the fixed-function pipeline
// would, and collects the distinct materials.
class TagDrawables : public osg::NodeVisitor
{
public:
    BakeScene* scene = nullptr;
    bool lines = false; ///< some geometry draws lines (LineEnds has work)

    TagDrawables() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    void apply(osg::Node& n) override
    {
        push(n.getStateSet());
        traverse(n);
        pop(n.getStateSet());
    }
    void apply(osg::Drawable& d) override
    {
        // Pop what was pushed, not what is there after: getOrCreateStateSet below may add one.
        const osg::StateSet* own = d.getStateSet();
        push(own);
        const ResolvedState state(_stack);
        ReliefMaterial m;
        if (const auto* mat = dynamic_cast<const osg::Material*>(state.attribute(osg::StateAttribute::MATERIAL)))
        {
            m.inherit = false;
            const osg::Material::Face faces[2] = {osg::Material::FRONT, osg::Material::BACK};
            for (int f = 0; f < 2; ++f)
            {
                m.emission[f] = detail::toGlm(mat->getEmission(faces[f]));
                m.ambient[f] = detail::toGlm(mat->getAmbient(faces[f]));
                m.diffuse[f] = detail::toGlm(mat->getDiffuse(faces[f]));
                m.specular[f] = detail::toGlm(mat->getSpecular(faces[f]));
                m.shininess[f] = std::clamp(mat->getShininess(faces[f]), 0.0f, 128.0f);
            }
            switch (mat->getColorMode())
            {
            case osg::Material::AMBIENT: m.colorMode = ReliefMaterial::ColorMode::Ambient; break;
            case osg::Material::DIFFUSE: m.colorMode = ReliefMaterial::ColorMode::Diffuse; break;
            case osg::Material::SPECULAR: m.colorMode = ReliefMaterial::ColorMode::Specular; break;
            case osg::Material::EMISSION: m.colorMode = ReliefMaterial::ColorMode::Emission; break;
            case osg::Material::AMBIENT_AND_DIFFUSE: m.colorMode = ReliefMaterial::ColorMode::AmbientAndDiffuse; break;
            default: m.colorMode = ReliefMaterial::ColorMode::Off; break;
            }
        }
        const int lighting = state.mode(GL_LIGHTING);
        m.lighting = lighting < 0 ? ReliefMaterial::Lighting::Inherit
            : lighting            ? ReliefMaterial::Lighting::On
                                  : ReliefMaterial::Lighting::Off;
        const auto* texture = dynamic_cast<const osg::Texture*>(state.textureAttribute(0, osg::StateAttribute::TEXTURE));
        // Fixed function samples a texture only where its target's mode is on.
        const bool textured = texture && state.textureMode(0, texture->getTextureTarget()) == 1;
        if (textured)
        {
            m.texture = ReliefMaterial::Texture::Modulate;
            if (const auto* env = dynamic_cast<const osg::TexEnv*>(state.textureAttribute(0, osg::StateAttribute::TEXENV)))
                switch (env->getMode())
                {
                case osg::TexEnv::REPLACE: m.texture = ReliefMaterial::Texture::Replace; break;
                case osg::TexEnv::DECAL: m.texture = ReliefMaterial::Texture::Decal; break;
                case osg::TexEnv::BLEND: m.texture = ReliefMaterial::Texture::Blend; break;
                case osg::TexEnv::ADD: m.texture = ReliefMaterial::Texture::Add; break;
                default: break;
                }
        }
        // Units 1 to 3 under the default texture environment (MODULATE) multiply the colour and
        // alpha as fixed function does, at the unit's own texture coordinates: where the mesh has
        // none for the unit, at GL's current (0, 0), one texel for the whole part (OSG's OBJ
        // reader puts an opacity map on unit 1 with no coordinates of its own, and what it draws
        // is that corner's alpha). Folded into the baked texture colour; other modes are left out.
        const osg::Texture* extra[kBakeExtraUnits] = {};
        for (unsigned unit = 1; unit <= kBakeExtraUnits; ++unit)
        {
            const auto* t = dynamic_cast<const osg::Texture*>(state.textureAttribute(unit, osg::StateAttribute::TEXTURE));
            if (!t || t->getTextureTarget() != GL_TEXTURE_2D || state.textureMode(unit, GL_TEXTURE_2D) != 1) continue;
            const auto* env = dynamic_cast<const osg::TexEnv*>(state.textureAttribute(unit, osg::StateAttribute::TEXENV));
            if (env && env->getMode() != osg::TexEnv::MODULATE)
            {
                if (!_otherModes) scene->notes.push_back("texture units above 0 with a mode other than MODULATE are left out");
                _otherModes = true;
                continue;
            }
            extra[unit - 1] = t;
            // Unit 0 untextured passes the colour on; the units above then modulate it.
            if (m.texture == ReliefMaterial::Texture::None) m.texture = ReliefMaterial::Texture::Modulate;
        }
        const osg::Geometry* g = d.asGeometry();
        if (g)
            for (unsigned p = 0; p < g->getNumPrimitiveSets(); ++p)
            {
                lines = lines || lineMode(g->getPrimitiveSet(p)->getMode());
            }
        const bool boundColors = g && g->getColorArray() && g->getColorArray()->getBinding() != osg::Array::BIND_OFF;
        bool vertexColor = boundColors;
        // One colour for the whole part (an overall binding, or every vertex the same, as OSG's
        // AC3D reader makes them): it belongs to the material, no texture of colours is needed.
        if (vertexColor)
        {
            const osg::Array* a = g->getColorArray();
            const osg::Vec4Array* c4 = dynamic_cast<const osg::Vec4Array*>(a);
            const osg::Vec4ubArray* c4ub = dynamic_cast<const osg::Vec4ubArray*>(a);
            auto at = [&](std::size_t k) {
                if (c4) return detail::toGlm((*c4)[k]);
                const osg::Vec4ub& u = (*c4ub)[k];
                return glm::vec4(u.r(), u.g(), u.b(), u.a()) / 255.0f;
            };
            const std::size_t n = c4 ? c4->size() : c4ub ? c4ub->size() : 0;
            bool uniform = n > 0 && (c4 || c4ub);
            for (std::size_t k = 1; k < n && uniform; ++k) uniform = at(k) == at(0);
            if (uniform)
            {
                m.vertexColor = at(0);
                vertexColor = false;
            }
        }
        // No colour array: fixed function draws with the current colour, which the material in
        // force set (osg::Material::apply: the term its colour mode names, the diffuse when off).
        // A part with a material of its own gets that colour here; one that inherits gets alpha
        // -1, which tells the imposter to take the material in force where it draws instead.
        if (!boundColors || g->getColorArray()->getNumElements() == 0)
        {
            if (m.inherit) m.vertexColor = glm::vec4(1.0f, 1.0f, 1.0f, -1.0f);
            else
                switch (m.colorMode)
                {
                case ReliefMaterial::ColorMode::Ambient: m.vertexColor = m.ambient[0]; break;
                case ReliefMaterial::ColorMode::Specular: m.vertexColor = m.specular[0]; break;
                case ReliefMaterial::ColorMode::Emission: m.vertexColor = m.emission[0]; break;
                default: m.vertexColor = m.diffuse[0]; break;
                }
        }
        // Under lighting the vertex colour counts only through the colour mode (GL_COLOR_MATERIAL),
        // which for a part with no material of its own is the one in force where it is drawn
        // (OSG's default: ambient and diffuse).
        const bool litColor = m.colorMode != ReliefMaterial::ColorMode::Off || m.inherit;
        if (vertexColor && (litColor || m.lighting == ReliefMaterial::Lighting::Off)) scene->vertexColors = true;

        int alphaFunc = 0;
        float alphaRef = 0.0f;
        if (state.mode(GL_ALPHA_TEST) == 1)
            if (const auto* af = dynamic_cast<const osg::AlphaFunc*>(state.attribute(osg::StateAttribute::ALPHAFUNC)))
            {
                alphaFunc = int(af->getFunction());
                alphaRef = af->getReferenceValue();
            }
        const bool blend = state.mode(GL_BLEND) == 1;
        m.blend = blend;
        if (!blend) scene->allBlended = false;
        // Alpha as fixed function computes it: the lit colour's alpha is the diffuse one (the
        // vertex colour's where the colour mode takes the diffuse), the unlit one the vertex
        // colour's; the texture multiplies it except in DECAL.
        const bool diffuseFromVertex =
            m.colorMode == ReliefMaterial::ColorMode::Diffuse || m.colorMode == ReliefMaterial::ColorMode::AmbientAndDiffuse;
        const int alphaSource = m.lighting == ReliefMaterial::Lighting::Off || diffuseFromVertex ? 1 : 0;

        auto indexOf = [&](const ReliefMaterial& x) {
            std::size_t index = 0;
            while (index < scene->materials.size() && scene->materials[index] != x) ++index;
            if (index == scene->materials.size())
            {
                if (scene->materials.size() < 256) scene->materials.push_back(x);
                else
                {
                    index = 255;
                    if (!_tooMany) scene->notes.push_back("materials beyond 256: drawn with the 256th");
                    _tooMany = true;
                }
            }
            return index;
        };
        const std::size_t index = indexOf(m);
        // Faces the mesh culls (GL_CULL_FACE on, osg::CullFace's mode, BACK without one): a view
        // that sees such a side names a twin of the material marked hidden, which the imposter
        // looks through (doc/design.md, "Culled faces"). bake.frag tells the sides by
        // gl_FrontFacing, which the mesh's osg::FrontFace decides in the bake as in the mesh.
        int cull = 0; // 1 back, 2 front, 3 both
        if (state.mode(GL_CULL_FACE) == 1)
        {
            const auto* cf = dynamic_cast<const osg::CullFace*>(state.attribute(osg::StateAttribute::CULLFACE));
            const osg::CullFace::Mode mode = cf ? cf->getMode() : osg::CullFace::BACK;
            cull = mode == osg::CullFace::BACK ? 1 : mode == osg::CullFace::FRONT ? 2 : 3;
            scene->culledFaces = true;
        }
        std::size_t hiddenIndex = index;
        if (cull)
        {
            ReliefMaterial twin = m;
            twin.hidden = true;
            hiddenIndex = indexOf(twin);
        }
        osg::StateSet* ss = d.getOrCreateStateSet();
        ss->addUniform(new osg::Uniform("osgRelief_materialIndex", float(index)));
        ss->addUniform(new osg::Uniform("osgRelief_cull", cull));
        ss->addUniform(new osg::Uniform("osgRelief_hiddenIndex", float(hiddenIndex)));
        ss->addUniform(new osg::Uniform("osgRelief_useVertexColor", vertexColor));
        ss->addUniform(
            new osg::Uniform("osgRelief_vertexColor", osg::Vec4(m.vertexColor.r, m.vertexColor.g, m.vertexColor.b, std::abs(m.vertexColor.a))));
        ss->addUniform(new osg::Uniform("osgRelief_useTexture", textured));
        ss->addUniform(new osg::Uniform("osgRelief_textureMode", int(m.texture)));
        ss->addUniform(new osg::Uniform("osgRelief_texture", 0));
        for (unsigned unit = 1; unit <= kBakeExtraUnits; ++unit)
        {
            const std::string k = std::to_string(unit);
            ss->addUniform(new osg::Uniform(("osgRelief_useTexture" + k).c_str(), extra[unit - 1] != nullptr));
            ss->addUniform(new osg::Uniform(("osgRelief_texture" + k).c_str(), int(unit)));
        }
        ss->addUniform(new osg::Uniform("osgRelief_alphaSource", alphaSource));
        ss->addUniform(new osg::Uniform("osgRelief_diffuseAlpha", m.diffuse[0].a));
        ss->addUniform(new osg::Uniform("osgRelief_alphaFunc", alphaFunc));
        ss->addUniform(new osg::Uniform("osgRelief_alphaRef", alphaRef));
        ss->addUniform(new osg::Uniform("osgRelief_blend", blend));
        // A cut-out: texture 0's alpha decides what is drawn (alpha-tested or blended, an image
        // with clear texels). The thin pass draws these (ThinPassCopy).
        bool cutOut = false;
        if (textured && (alphaFunc != 0 || blend) && m.texture != ReliefMaterial::Texture::Decal)
            for (unsigned k = 0; k < texture->getNumImages() && !cutOut; ++k)
                cutOut = texture->getImage(k) && texture->getImage(k)->isImageTranslucent();
        ss->addUniform(new osg::Uniform("osgRelief_cutOut", cutOut));
        if (cutOut) scene->cutOuts = true;
        // GL_NORMALIZE or GL_RESCALE_NORMAL: fixed function lights with unit normals then.
        ss->addUniform(new osg::Uniform("osgRelief_normalize", state.mode(GL_NORMALIZE) == 1 || state.mode(GL_RESCALE_NORMAL) == 1));
        pop(own);
    }

private:
    std::vector<const osg::StateSet*> _stack;
    bool _tooMany = false;
    bool _otherModes = false;
    void push(const osg::StateSet* s)
    {
        if (s) _stack.push_back(s);
    }
    void pop(const osg::StateSet* s)
    {
        if (s) _stack.pop_back();
    }
};

}

BakeScene prepareBakeScene(osg::Node* node, bool dropNonFinite)
{
    BakeScene s;
    s.graph = static_cast<osg::Node*>(
        node->clone(osg::CopyOp::DEEP_COPY_NODES | osg::CopyOp::DEEP_COPY_DRAWABLES | osg::CopyOp::DEEP_COPY_STATESETS));
    if (dropNonFinite)
    {
        DropNonFiniteTriangles clean;
        s.graph->accept(clean);
    }
    TagDrawables tag;
    tag.scene = &s;
    s.graph->accept(tag);
    if (s.materials.empty()) s.materials.push_back(ReliefMaterial());
    // Tagged first, so that the copies share the tagged state sets (and the arrays); made only
    // where the tagging saw what they draw.
    if (tag.lines) s.lineEnds = passCopy(s.graph.get(), lineEnds);
    if (s.cutOuts) s.thinGraph = passCopy(s.graph.get(), cutOutTriangles);
    VertexNormalsDiffer differ;
    s.graph->accept(differ);
    if (differ.found)
    {
        s.triangleGraph = passCopy(s.graph.get(), asTriangles);
        s.lineGraph = passCopy(s.graph.get(), linesAndPoints);
    }
    return s;
}

osg::ref_ptr<osg::Program> bakeProgram()
{
    osg::ref_ptr<osg::Program> p = new osg::Program;
    p->setName("osgRelief_bake");
    p->addShader(new osg::Shader(osg::Shader::VERTEX, shaderSource("bake.vert")));
    p->addShader(new osg::Shader(osg::Shader::FRAGMENT, shaderSource("bake.frag")));
    return p;
}

namespace {
// bake.vert with its outputs renamed to what a geometry stage reads (it writes the originals),
// that stage, and bake.frag with `define` after its first line (none where empty).
osg::ref_ptr<osg::Program> bakeGeometryProgram(const char* name, const char* geometry, const char* define)
{
    static const std::regex outputs("\\bosgRelief_(n|c|tc|tc1|tc2|tc3|thin|thinAxis|thinAt|thinTc01|thinTc2|n0|n1|n2|bary)\\b");
    const std::string vertex = std::regex_replace(shaderSource("bake.vert"), outputs, "osgReliefV_$1");
    osg::ref_ptr<osg::Program> p = new osg::Program;
    p->setName(name);
    p->addShader(new osg::Shader(osg::Shader::VERTEX, vertex));
    p->addShader(new osg::Shader(osg::Shader::GEOMETRY, shaderSource(geometry)));
    std::string fragment = shaderSource("bake.frag");
    if (*define)
    {
        const std::size_t line = fragment.find('\n');
        fragment.insert(line == std::string::npos ? fragment.size() : line + 1, std::string(define) + "\n");
    }
    p->addShader(new osg::Shader(osg::Shader::FRAGMENT, fragment));
    return p;
}
}

osg::ref_ptr<osg::Program> bakeThinProgram()
{
    // bake.frag told it draws lines and points made by the geometry stage, which have no side.
    return bakeGeometryProgram("osgRelief_bakeThin", "bake_thin.geom", "#define OSGRELIEF_THIN_PASS 1");
}

osg::ref_ptr<osg::Program> bakeVertexNormalsProgram()
{
    return bakeGeometryProgram("osgRelief_bakeVertexNormals", "bake_vertex.geom", "");
}

}
}
