#include "City.h"
#include "MeshBuilder.h"

#include <osgRelief/HeadlessContext>
#include <osgRelief/ShaderSource>
#include <osgRelief/ReliefBaker>
#include <osgRelief/Version>

#include <osg/Geometry>
#include <osg/Material>
#include <osg/MatrixTransform>
#include <osg/Notify>
#include <osg/PagedLOD>
#include <osg/TriangleFunctor>
#include <osgDB/FileNameUtils>
#include <osgDB/Registry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

namespace osgReliefScenes {

namespace {

// Bumped whenever the generator's geometry changes for the same parameters: old bakes go stale.
const int kGeneratorVersion = 1;

osg::Vec4 rgb(const float c[3]) { return osg::Vec4(c[0], c[1], c[2], 1.0f); }

// One rectangular section of a building: footprint w x d centred on the origin, floors
// [firstFloor, lastFloor) starting at height z0.
struct Section
{
    double w, d, z0;
    int floors;
    bool top;
};

void buildSection(MeshBuilder& m, const ArchetypeParams& p, const Section& s, std::mt19937& rng)
{
    const osg::Vec4 wall = rgb(p.wall), trim = rgb(p.trim), glass = rgb(p.glass), roof = rgb(p.roof);
    const osg::Vec3 up(0, 0, 1);
    const float fh = float(p.floorHeight), r = float(p.recess);
    const float hw = float(s.w / 2), hd = float(s.d / 2);
    struct Side
    {
        osg::Vec3 origin, t, out;
        float length;
    };
    const Side sides[4] = {{osg::Vec3(-hw, -hd, 0), osg::Vec3(1, 0, 0), osg::Vec3(0, -1, 0), float(s.w)},
                           {osg::Vec3(hw, -hd, 0), osg::Vec3(0, 1, 0), osg::Vec3(1, 0, 0), float(s.d)},
                           {osg::Vec3(hw, hd, 0), osg::Vec3(-1, 0, 0), osg::Vec3(0, 1, 0), float(s.w)},
                           {osg::Vec3(-hw, hd, 0), osg::Vec3(0, -1, 0), osg::Vec3(-1, 0, 0), float(s.d)}};
    const float top = float(s.z0) + fh * s.floors;
    for (int side = 0; side < 4; ++side)
    {
        const Side& sd = sides[side];
        // P(u, z, in): along the facade, up, and into the wall.
        auto P = [&](float u, float z, float in) { return sd.origin + sd.t * u + up * z - sd.out * in; };
        const int columns = std::max(2, int(std::lround(sd.length / p.bayWidth)));
        const float cw = sd.length / float(columns);
        for (int f = 0; f < s.floors; ++f)
        {
            const float z0 = float(s.z0) + fh * f, z1 = z0 + fh;
            const bool shop = s.z0 == 0.0 && f == 0;
            for (int c = 0; c < columns; ++c)
            {
                const float u0 = cw * c, u1 = u0 + cw;
                const float ou0 = u0 + cw * (shop ? 0.1f : 0.22f), ou1 = u1 - cw * (shop ? 0.1f : 0.22f);
                const float oz0 = z0 + fh * (shop ? 0.08f : 0.28f), oz1 = z1 - fh * 0.18f;
                // The wall around the opening, the four reveals, the glass.
                m.quad(P(u0, z0, 0), P(u1, z0, 0), P(u1, oz0, 0), P(u0, oz0, 0), sd.out, wall);
                m.quad(P(u0, oz1, 0), P(u1, oz1, 0), P(u1, z1, 0), P(u0, z1, 0), sd.out, wall);
                m.quad(P(u0, oz0, 0), P(ou0, oz0, 0), P(ou0, oz1, 0), P(u0, oz1, 0), sd.out, wall);
                m.quad(P(ou1, oz0, 0), P(u1, oz0, 0), P(u1, oz1, 0), P(ou1, oz1, 0), sd.out, wall);
                m.quad(P(ou0, oz0, 0), P(ou0, oz0, r), P(ou0, oz1, r), P(ou0, oz1, 0), sd.t, trim);
                m.quad(P(ou1, oz0, 0), P(ou1, oz0, r), P(ou1, oz1, r), P(ou1, oz1, 0), -sd.t, trim);
                m.quad(P(ou0, oz0, 0), P(ou1, oz0, 0), P(ou1, oz0, r), P(ou0, oz0, r), up, trim);
                m.quad(P(ou0, oz1, 0), P(ou1, oz1, 0), P(ou1, oz1, r), P(ou0, oz1, r), -up, trim);
                m.quad(P(ou0, oz0, r), P(ou1, oz0, r), P(ou1, oz1, r), P(ou0, oz1, r), sd.out, glass);
                // A mullion, and a sill standing out of the wall.
                const float mu = 0.5f * (ou0 + ou1);
                m.box(P(mu, 0.5f * (oz0 + oz1), r - 0.05f), sd.t * 0.05f, sd.out * 0.05f, up * (0.5f * (oz1 - oz0)), trim);
                if (!shop) m.box(P(mu, oz0 - 0.06f, -0.08f), sd.t * (0.5f * (ou1 - ou0) + 0.12f), sd.out * 0.1f, up * 0.06f, trim);
                // Balconies on the front.
                if (side == 0 && p.balconyEvery > 0 && f > 0 && f % p.balconyEvery == 0 && c % 2 == 0)
                {
                    const float bw = 0.5f * cw * 0.9f, depth = 1.2f;
                    const osg::Vec3 slab = P(mu, z0, -0.5f * depth);
                    m.box(slab, sd.t * bw, sd.out * (0.5f * depth), up * 0.08f, trim);
                    m.box(P(mu, z0 + 0.5f, -depth + 0.03f), sd.t * bw, sd.out * 0.03f, up * 0.5f, trim);
                    for (float e : {-1.0f, 1.0f})
                        m.box(P(mu + e * (bw - 0.03f), z0 + 0.5f, -0.5f * depth), sd.t * 0.03f, sd.out * (0.5f * depth), up * 0.5f, trim);
                }
            }
            // A ledge at every floor line.
            if (p.ledges && f > 0) m.box(P(0.5f * sd.length, z0, -0.1f), sd.t * (0.5f * sd.length + 0.1f), sd.out * 0.1f, up * 0.1f, trim);
        }
        // Cornice (two steps) on the top section, a parapet on every roof.
        if (s.top && p.cornice)
        {
            m.box(P(0.5f * sd.length, top - 0.25f, -0.2f), sd.t * (0.5f * sd.length + 0.2f), sd.out * 0.2f, up * 0.25f, trim);
            m.box(P(0.5f * sd.length, top + 0.1f, -0.35f), sd.t * (0.5f * sd.length + 0.35f), sd.out * 0.35f, up * 0.1f, trim);
        }
        m.box(P(0.5f * sd.length, top + 0.6f, 0.15f), sd.t * (0.5f * sd.length - 0.15f), sd.out * 0.15f, up * 0.6f, wall);
    }
    // The roof, and what stands on the top one.
    m.quad(osg::Vec3(-hw, -hd, top), osg::Vec3(hw, -hd, top), osg::Vec3(hw, hd, top), osg::Vec3(-hw, hd, top), up, roof);
    if (!s.top) return;
    std::uniform_real_distribution<float> ux(-hw + 2.0f, hw - 2.0f), uy(-hd + 2.0f, hd - 2.0f), size(0.6f, 1.4f);
    for (int k = 0; k < p.roofUnits; ++k)
    {
        const float a = size(rng), b = size(rng), h = size(rng);
        m.box(osg::Vec3(ux(rng), uy(rng), top + h), osg::Vec3(a, 0, 0), osg::Vec3(0, b, 0), osg::Vec3(0, 0, h), trim);
    }
    if (p.waterTank)
    {
        const osg::Vec3 base(ux(rng), uy(rng), top);
        for (float ex : {-1.0f, 1.0f})
            for (float ey : {-1.0f, 1.0f})
                m.box(base + osg::Vec3(ex, ey, 1.0f), osg::Vec3(0.1f, 0, 0), osg::Vec3(0, 0.1f, 0), osg::Vec3(0, 0, 1.0f), roof);
        m.cylinder(base + osg::Vec3(0, 0, 2.0f), 1.6f, 2.5f, 16, osg::Vec4(0.45f, 0.35f, 0.28f, 1.0f));
    }
    // An antenna.
    m.box(osg::Vec3(0.3f * hw, -0.2f * hd, top + 2.5f), osg::Vec3(0.06f, 0, 0), osg::Vec3(0, 0.06f, 0), osg::Vec3(0, 0, 2.5f), trim);
}

std::uint64_t fnv1a(const std::string& s)
{
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char ch : s) h = (h ^ ch) * 1099511628211ull;
    return h;
}

// Counts what cull sends to draw: meshes (with their triangles) or imposters.
class CountDraws : public osg::NodeCallback
{
public:
    CountDraws(std::shared_ptr<CityCounters> counters, bool mesh, long triangles)
        : _counters(std::move(counters)), _mesh(mesh), _triangles(triangles)
    {}
    void operator()(osg::Node* node, osg::NodeVisitor* nv) override
    {
        (_mesh ? _counters->meshes : _counters->imposters) += 1;
        _counters->triangles += _triangles;
        traverse(node, nv);
    }

private:
    std::shared_ptr<CityCounters> _counters;
    bool _mesh;
    long _triangles;
};

}

osg::ref_ptr<osg::Callback> makeDrawCounter(std::shared_ptr<CityCounters> counters, bool mesh, long triangles)
{
    return new CountDraws(std::move(counters), mesh, triangles);
}

namespace {

osg::ref_ptr<osg::Node> placeBuilding(const Placement& pl, const Archetype& a, const CityOptions& o,
                                      osg::ref_ptr<osgRelief::ReliefLOD>* lodOut)
{
    osg::ref_ptr<osg::MatrixTransform> xf =
        new osg::MatrixTransform(osg::Matrix::scale(pl.scale, pl.scale, pl.scale) * osg::Matrix::rotate(pl.heading, osg::Vec3d(0, 0, 1)) *
                                 osg::Matrix::translate(pl.position));
    xf->getOrCreateStateSet()->addUniform(new osg::Uniform("osgRelief_tint", pl.tint), osg::StateAttribute::OVERRIDE);
    osg::ref_ptr<osgRelief::ReliefLOD> lod = new osgRelief::ReliefLOD;
    lod->addChild(a.mesh.get());
    lod->addChild(a.imposter.get());
    lod->setThreshold(o.threshold);
    lod->setCrossFadeBand(o.crossFadeBand);
    xf->addChild(lod.get());
    if (lodOut) *lodOut = lod;
    return xf;
}

// Builds the tiles of paged cities when the DatabasePager asks for
// "<city>_<x>_<y>.osgreliefcitytile". One reader for the process; each city registers its data
// under its own number, and a city that is gone makes its tiles fail to load, not misload.
struct TileData
{
    std::vector<Archetype> archetypes;
    CityLayout layout;
    CityOptions options;
    /** A paged scene from a file (pageScene): each tile's parts, held here. */
    std::map<std::pair<int, int>, std::vector<osg::ref_ptr<osg::Node>>> sceneTiles;
};

class TileReader : public osgDB::ReaderWriter
{
public:
    TileReader() { supportsExtension("osgreliefcitytile", "a tile of an osgRelief city, made on demand"); }
    const char* className() const override { return "osgRelief city tiles"; }

    static int add(const std::shared_ptr<const TileData>& data)
    {
        static std::once_flag once;
        std::call_once(once, [] { osgDB::Registry::instance()->addReaderWriter(new TileReader); });
        std::lock_guard<std::mutex> lock(mutex());
        cities().push_back(data);
        return int(cities().size()) - 1;
    }

    ReadResult readNode(const std::string& file, const Options*) const override
    {
        if (osgDB::getLowerCaseFileExtension(file) != "osgreliefcitytile") return ReadResult::FILE_NOT_HANDLED;
        int id = 0, x = 0, y = 0;
        if (std::sscanf(osgDB::getSimpleFileName(file).c_str(), "%d_%d_%d", &id, &x, &y) != 3)
            return ReadResult(file + ": not a tile name (<city>_<x>_<y>.osgreliefcitytile)");
        std::shared_ptr<const TileData> data;
        {
            std::lock_guard<std::mutex> lock(mutex());
            if (id >= 0 && id < int(cities().size())) data = cities()[std::size_t(id)].lock();
        }
        if (!data) return ReadResult(file + ": city " + std::to_string(id) + " no longer exists");
        osg::ref_ptr<osg::Group> tile = new osg::Group;
        const auto parts = data->sceneTiles.find({x, y});
        if (parts != data->sceneTiles.end())
            for (const auto& n : parts->second) tile->addChild(n.get());
        for (const Placement& pl : data->layout.placements)
            if (pl.tileX == x && pl.tileY == y)
                tile->addChild(placeBuilding(pl, data->archetypes[std::size_t(pl.archetype)], data->options, nullptr));
        return tile.release();
    }

private:
    static std::mutex& mutex()
    {
        static std::mutex m;
        return m;
    }
    static std::vector<std::weak_ptr<const TileData>>& cities()
    {
        static std::vector<std::weak_ptr<const TileData>> c;
        return c;
    }
};

}

double ArchetypeParams::height() const { return floorHeight * floors; }

std::string ArchetypeParams::key() const
{
    std::ostringstream k;
    k << std::setprecision(9) << "v" << kGeneratorVersion << " i" << index << " w" << width << " d" << depth << " f" << floors << " h"
      << floorHeight << " b" << bayWidth << " r" << recess << " bal" << balconyEvery << " l" << ledges << " c" << cornice << " u"
      << roofUnits << " t" << waterTank << " s" << setbackFloors;
    for (const float* col : {wall, trim, glass, roof}) k << " " << col[0] << "," << col[1] << "," << col[2];
    return k.str();
}

ArchetypeParams archetypeParams(int index, unsigned seed)
{
    std::mt19937 rng(seed * 7919u + unsigned(index) * 104729u);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    ArchetypeParams p;
    p.index = index;
    const int kind = index % 4; // 0 tower, 1 slab with balconies, 2 low block, 3 classic
    p.width = kind == 0 ? 18 + 10 * u(rng) : kind == 1 ? 28 + 8 * u(rng) : 16 + 12 * u(rng);
    p.depth = kind == 1 ? 12 + 4 * u(rng) : 12 + 10 * u(rng);
    p.floors = kind == 0 ? 16 + int(10 * u(rng)) : kind == 1 ? 7 + int(6 * u(rng)) : kind == 2 ? 5 + int(3 * u(rng)) : 6 + int(6 * u(rng));
    p.floorHeight = kind == 3 ? 3.6 : 3.1 + 0.3 * u(rng);
    p.bayWidth = 2.8 + 1.2 * u(rng);
    p.recess = 0.25 + 0.25 * u(rng);
    p.balconyEvery = kind == 1 ? 1 : kind == 3 && u(rng) < 0.5 ? 2 : 0;
    p.ledges = kind != 0 || u(rng) < 0.3;
    p.cornice = kind >= 2;
    p.roofUnits = 2 + int(5 * u(rng));
    p.waterTank = kind == 3 || u(rng) < 0.3;
    p.setbackFloors = kind == 0 ? p.floors - 4 - int(4 * u(rng)) : 0;
    const float warm = float(u(rng));
    const float wall[3] = {0.62f + 0.3f * warm, 0.58f + 0.25f * float(u(rng)), 0.5f + 0.2f * (1.0f - warm)};
    std::copy(wall, wall + 3, p.wall);
    const float g = 0.2f + 0.15f * float(u(rng));
    const float glass[3] = {g, g + 0.06f, g + 0.14f};
    std::copy(glass, glass + 3, p.glass);
    // Keep every archetype within 5,000 to 50,000 triangles.
    for (int guard = 0; guard < 64; ++guard)
    {
        const unsigned n = countTriangles(*buildArchetypeMesh(p));
        if (n > 48000 && p.floors > 3) --p.floors;
        else if (n < 5500)
        {
            p.bayWidth = std::max(1.8, p.bayWidth * 0.9);
            ++p.floors;
        }
        else break;
        if (p.setbackFloors >= p.floors) p.setbackFloors = std::max(0, p.floors - 3);
    }
    return p;
}

osg::ref_ptr<osg::Geode> buildArchetypeMesh(const ArchetypeParams& p)
{
    MeshBuilder m;
    std::mt19937 rng(unsigned(p.index) * 31337u + 1u);
    if (p.setbackFloors > 0 && p.setbackFloors < p.floors)
    {
        buildSection(m, p, Section{p.width, p.depth, 0.0, p.setbackFloors, false}, rng);
        buildSection(m, p, Section{p.width * 0.7, p.depth * 0.7, p.floorHeight * p.setbackFloors, p.floors - p.setbackFloors, true}, rng);
    }
    else buildSection(m, p, Section{p.width, p.depth, 0.0, p.floors, true}, rng);
    return toGeode(m, "archetype " + std::to_string(p.index));
}

unsigned countTriangles(const osg::Node& node)
{
    struct Count
    {
        unsigned n = 0;
        void operator()(const osg::Vec3&, const osg::Vec3&, const osg::Vec3&) { ++n; }
    };
    struct Visitor : osg::NodeVisitor
    {
        unsigned n = 0;
        Visitor() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
        void apply(osg::Drawable& d) override
        {
            osg::TriangleFunctor<Count> f;
            d.accept(f);
            n += f.n;
        }
    } v;
    const_cast<osg::Node&>(node).accept(v);
    return v.n;
}

CityLayout layoutCity(int buildings, int archetypes, unsigned seed)
{
    CityLayout c;
    const double lot = 44.0;
    c.street = 18.0;
    c.blockSizeX = 5 * lot;
    c.blockSizeY = 2 * lot;
    const int blocks = std::max(1, (buildings + 9) / 10);
    const double pitchX = c.blockSizeX + c.street, pitchY = c.blockSizeY + c.street;
    c.blocksX = std::max(1, int(std::lround(std::sqrt(blocks * pitchY / pitchX))));
    c.blocksY = (blocks + c.blocksX - 1) / c.blocksX;
    std::mt19937 rng(seed * 2654435761u + 17u);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int b = 0; b < blocks && int(c.placements.size()) < buildings; ++b)
    {
        const int bx = b % c.blocksX, by = b / c.blocksX;
        for (int k = 0; k < 10 && int(c.placements.size()) < buildings; ++k)
        {
            const int lx = k % 5, ly = k / 5;
            Placement pl;
            pl.archetype = int(u(rng) * archetypes) % archetypes;
            pl.position = osg::Vec3d(bx * pitchX + (lx + 0.5) * lot, by * pitchY + (ly + 0.5) * lot, 0.0);
            // Fronts face the street: the near row turned to -y, the far row to +y.
            pl.heading = (ly == 0 ? 0.0 : osg::PI) + osg::DegreesToRadians(4.0 * (u(rng) - 0.5));
            pl.scale = 0.85 + 0.3 * u(rng);
            const float t = float(0.78 + 0.22 * u(rng));
            pl.tint = osg::Vec4(t * float(0.92 + 0.08 * u(rng)), t * float(0.92 + 0.08 * u(rng)), t * float(0.92 + 0.08 * u(rng)), 1.0f);
            pl.tileX = bx;
            pl.tileY = by;
            c.placements.push_back(pl);
        }
    }
    c.bounds.expandBy(osg::Vec3d(-c.street, -c.street, 0.0));
    c.bounds.expandBy(osg::Vec3d(c.blocksX * pitchX, c.blocksY * pitchY, 120.0));
    return c;
}

osg::ref_ptr<osg::Node> buildGround(const CityLayout& c)
{
    MeshBuilder m;
    const osg::Vec3 up(0, 0, 1);
    const osg::BoundingBoxd& b = c.bounds;
    const float margin = 400.0f;
    // Layers far enough apart for a 24-bit depth buffer at a few kilometres: fields 0.3 m
    // below the asphalt, blocks as 0.15 m kerbs above it.
    const float x0 = float(b.xMin()), y0 = float(b.yMin()), x1 = float(b.xMax()), y1 = float(b.yMax());
    m.quad(osg::Vec3(x0 - margin, y0 - margin, -0.3f), osg::Vec3(x1 + margin, y0 - margin, -0.3f),
           osg::Vec3(x1 + margin, y1 + margin, -0.3f), osg::Vec3(x0 - margin, y1 + margin, -0.3f), up, osg::Vec4(0.36f, 0.42f, 0.3f, 1.0f));
    m.quad(osg::Vec3(x0, y0, 0.0f), osg::Vec3(x1, y0, 0.0f), osg::Vec3(x1, y1, 0.0f), osg::Vec3(x0, y1, 0.0f), up,
           osg::Vec4(0.25f, 0.25f, 0.27f, 1.0f));
    const double pitchX = c.blockSizeX + c.street, pitchY = c.blockSizeY + c.street;
    const osg::Vec4 paving(0.6f, 0.58f, 0.54f, 1.0f);
    for (int bx = 0; bx < c.blocksX; ++bx)
        for (int by = 0; by < c.blocksY; ++by)
        {
            const osg::Vec3 centre(float((bx * pitchX) + 0.5 * c.blockSizeX), float((by * pitchY) + 0.5 * c.blockSizeY), 0.075f);
            m.box(centre, osg::Vec3(float(0.5 * c.blockSizeX), 0, 0), osg::Vec3(0, float(0.5 * c.blockSizeY), 0), osg::Vec3(0, 0, 0.075f),
                  paving);
        }
    return toGeode(m, "ground");
}

osg::ref_ptr<osg::Program> meshProgram()
{
    osg::ref_ptr<osg::Program> p = new osg::Program;
    p->setName("osgRelief_cityMesh");
    p->addShader(new osg::Shader(osg::Shader::VERTEX, osgRelief::shaderSource("city_mesh.vert")));
    p->addShader(new osg::Shader(osg::Shader::FRAGMENT, osgRelief::shaderSource("city_mesh.frag")));
    return p;
}

void City::setShowChoice(bool show)
{
    for (Archetype& a : archetypes)
    {
        osg::StateSet* ms = a.mesh->getOrCreateStateSet();
        osg::StateSet* is = a.imposter->getOrCreateStateSet();
        if (show)
        {
            // PROTECTED: the placements' OVERRIDE tints do not reach these.
            ms->addUniform(new osg::Uniform("osgRelief_tint", osg::Vec4(1.0f, 0.35f, 0.3f, 1.0f)), osg::StateAttribute::PROTECTED);
            is->addUniform(new osg::Uniform("osgRelief_tint", osg::Vec4(0.35f, 1.0f, 0.4f, 1.0f)), osg::StateAttribute::PROTECTED);
        }
        else
        {
            ms->removeUniform("osgRelief_tint");
            is->addUniform(new osg::Uniform("osgRelief_tint", osg::Vec4(1, 1, 1, 1)));
        }
    }
}

bool buildCity(const CityOptions& o, City& city, std::string& error)
{
    if (o.buildings < 1 || o.archetypes < 1 || o.archetypes > 1000)
    {
        error = "city: buildings " + std::to_string(o.buildings) + " and archetypes " + std::to_string(o.archetypes) +
            " must be >= 1 (archetypes at most 1000)";
        return false;
    }
    city.archetypes.clear();
    city.archetypes.resize(std::size_t(o.archetypes));
    for (int i = 0; i < o.archetypes; ++i)
    {
        Archetype& a = city.archetypes[std::size_t(i)];
        a.params = archetypeParams(i, o.seed);
        a.mesh = buildArchetypeMesh(a.params);
        a.triangles = countTriangles(*a.mesh);
    }
    if (!o.cacheDir.empty())
    {
        std::error_code ec;
        std::filesystem::create_directories(o.cacheDir, ec);
        if (ec)
        {
            error = "city: cache folder " + o.cacheDir + ": " + ec.message();
            return false;
        }
    }

    // Bake each archetype once, on as many threads (each with its own headless context) as
    // asked, taking what the cache holds.
    const auto start = std::chrono::steady_clock::now();
    osgRelief::BakeOptions bake;
    bake.depthResolution = o.depthResolution;
    bake.colorResolution = o.colorResolution;
    bake.methods = {osgRelief::Method::MaxMip};
    bake.layout = o.layout;
    bake.hullViews = o.hullViews;
    bake.carveResolution = o.carveResolution;
    bake.threads = 1;
    auto cachePath = [&](const Archetype& a) {
        std::ostringstream key;
        key << a.params.key() << " " << osgRelief::bakeOptionsKey(bake);
        std::ostringstream name;
        name << "archetype" << std::setw(3) << std::setfill('0') << a.params.index << "-" << std::hex << std::setw(16) << fnv1a(key.str())
             << ".relief";
        return (std::filesystem::path(o.cacheDir) / name.str()).string();
    };
    std::atomic<int> next{0}, done{0}, cached{0};
    std::mutex mutex;
    std::string firstError;
    const int jobs = std::max(1, std::min(o.archetypes, o.jobs > 0 ? o.jobs : int(std::max(1u, std::thread::hardware_concurrency()))));
    auto worker = [&] {
        osg::ref_ptr<osgRelief::HeadlessContext> context;
        for (int i = next++; i < o.archetypes; i = next++)
        {
            Archetype& a = city.archetypes[std::size_t(i)];
            osgRelief::ReliefAsset asset;
            std::string err;
            const std::string path = o.cacheDir.empty() ? std::string() : cachePath(a);
            bool have = !path.empty() && std::filesystem::exists(path) && osgRelief::readReliefAsset(path, asset, err);
            if (!have && !path.empty() && std::filesystem::exists(path))
                OSG_WARN << "city: cached bake " << path << " is unusable (" << err << "); baking again" << std::endl;
            a.fromCache = have;
            if (!have)
            {
                if (!context)
                {
                    context = osgRelief::HeadlessContext::create(err);
                    if (context)
                    {
                        std::lock_guard<std::mutex> lock(mutex);
                        if (city.renderer.empty()) city.renderer = context->description();
                    }
                }
                osgRelief::BakeReport report;
                osg::ref_ptr<osg::Node> mesh = static_cast<osg::Node*>(a.mesh->clone(osg::CopyOp::SHALLOW_COPY));
                if (!context || !osgRelief::ReliefBaker(context.get()).bake(mesh.get(), bake, asset, report, err))
                {
                    std::lock_guard<std::mutex> lock(mutex);
                    if (firstError.empty()) firstError = "city: archetype " + std::to_string(i) + ": " + err;
                    return;
                }
                if (!path.empty() && !osgRelief::writeReliefAsset(asset, path, err))
                    OSG_WARN << "city: bake not cached: " << err << std::endl;
            }
            a.imposter = new osgRelief::ReliefImposter;
            if (!a.imposter->setAsset(asset, err))
            {
                std::lock_guard<std::mutex> lock(mutex);
                if (firstError.empty()) firstError = "city: archetype " + std::to_string(i) + ": " + err;
                return;
            }
            a.imposter->setName("archetype " + std::to_string(i) + " imposter");
            cached += have;
            const int d = ++done;
            if (o.progress)
            {
                std::lock_guard<std::mutex> lock(mutex);
                o.progress(d, o.archetypes, cached.load());
            }
        }
    };
    std::vector<std::thread> threads;
    for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
    worker();
    for (std::thread& t : threads) t.join();
    if (!firstError.empty())
    {
        error = firstError;
        return false;
    }
    city.cached = cached;
    city.baked = o.archetypes - cached;
    city.bakeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    // Shared per archetype: the mesh, the imposter and their draw counters.
    for (Archetype& a : city.archetypes)
    {
        a.mesh->setCullCallback(makeDrawCounter(city.counters, true, long(a.triangles)));
        a.imposter->setCullCallback(makeDrawCounter(city.counters, false, 0));
    }

    city.layout = layoutCity(o.buildings, o.archetypes, o.seed);
    city.root = new osg::Group;
    city.root->setName("osgRelief city");
    osg::StateSet* ss = city.root->getOrCreateStateSet();
    ss->setAttributeAndModes(meshProgram().get());
    ss->addUniform(new osg::Uniform("osgRelief_tint", osg::Vec4(1, 1, 1, 1)));
    // The buildings' vertex colours are their ambient and diffuse (as osgViewer's global default
    // material has them): the mesh program does so, and the imposters shade as the material in
    // force says. Without it, OpenGL's default material would light them white.
    osg::ref_ptr<osg::Material> material = new osg::Material;
    material->setColorMode(osg::Material::AMBIENT_AND_DIFFUSE);
    ss->setAttributeAndModes(material.get());
    city.root->addChild(buildGround(city.layout).get());
    city.lods.clear();
    if (o.tileBlocks <= 0)
    {
        for (const Placement& pl : city.layout.placements)
        {
            osg::ref_ptr<osgRelief::ReliefLOD> lod;
            city.root->addChild(placeBuilding(pl, city.archetypes[std::size_t(pl.archetype)], o, &lod).get());
            city.lods.push_back(lod);
        }
        return true;
    }
    // Paged: one PagedLOD per tile of tileBlocks x tileBlocks blocks, made by TileReader. The
    // city root keeps the tile data alive (as user data); the reader only holds it weakly.
    auto data = std::make_shared<TileData>();
    data->archetypes = city.archetypes;
    data->layout = city.layout;
    data->options = o;
    for (Placement& pl : data->layout.placements)
    {
        pl.tileX /= o.tileBlocks;
        pl.tileY /= o.tileBlocks;
    }
    city.tileData = data;
    const int id = TileReader::add(data);
    const double pitchX = city.layout.blockSizeX + city.layout.street, pitchY = city.layout.blockSizeY + city.layout.street;
    const int tilesX = (city.layout.blocksX + o.tileBlocks - 1) / o.tileBlocks,
              tilesY = (city.layout.blocksY + o.tileBlocks - 1) / o.tileBlocks;
    for (int ty = 0; ty < tilesY; ++ty)
        for (int tx = 0; tx < tilesX; ++tx)
        {
            osg::ref_ptr<osg::PagedLOD> tile = new osg::PagedLOD;
            tile->setFileName(0, std::to_string(id) + "_" + std::to_string(tx) + "_" + std::to_string(ty) + ".osgreliefcitytile");
            tile->setRange(0, 0.0f, float(o.pageRange));
            tile->setCenterMode(osg::LOD::USER_DEFINED_CENTER);
            const double sx = o.tileBlocks * pitchX, sy = o.tileBlocks * pitchY;
            tile->setCenter(osg::Vec3d((tx + 0.5) * sx, (ty + 0.5) * sy, 30.0));
            tile->setRadius(float(0.5 * std::sqrt(sx * sx + sy * sy + 120.0 * 120.0)));
            city.root->addChild(tile.get());
        }
    city.layout.placements = data->layout.placements;
    return true;
}

osg::ref_ptr<osg::Group> pageScene(osg::Node* scene, double tileSize, double pageRange, std::shared_ptr<const void>& tileData,
                                   int& tiles)
{
    tiles = 0;
    if (!scene || !(tileSize > 0.0) || !(pageRange > 0.0)) return nullptr;
    // The parts: the children of the first plain osg::Group down from the root that has several
    // (a transform, a LOD, a switch or a ReliefLOD is a part itself: its children mean something
    // together). Groups passed through must carry no state of their own.
    auto plainGroup = [](osg::Node* n) { return n && std::strcmp(n->className(), "Group") == 0 ? n->asGroup() : nullptr; };
    osg::ref_ptr<osg::Node> top = scene;
    for (int depth = 0; depth < 64; ++depth)
    {
        osg::Group* g = plainGroup(top.get());
        if (!g || g->getNumChildren() != 1 || g->getStateSet()) break;
        top = g->getChild(0);
    }
    osg::Group* group = plainGroup(top.get());
    auto data = std::make_shared<TileData>();
    osg::ref_ptr<osg::Group> root = new osg::Group;
    root->setName(scene->getName());
    if (group) root->setStateSet(group->getStateSet());
    std::map<std::pair<int, int>, osg::BoundingSphere> bounds;
    const unsigned n = group ? group->getNumChildren() : 1;
    for (unsigned k = 0; k < n; ++k)
    {
        osg::Node* part = group ? group->getChild(k) : top.get();
        const osg::BoundingSphere b = part ? part->getBound() : osg::BoundingSphere();
        if (!b.valid() || !std::isfinite(b.center().x()) || !std::isfinite(b.center().y()))
        {
            if (part) root->addChild(part); // not placeable: always there
            continue;
        }
        const std::pair<int, int> cell(int(std::floor(b.center().x() / tileSize)), int(std::floor(b.center().y() / tileSize)));
        data->sceneTiles[cell].push_back(part);
        bounds[cell].expandBy(b);
    }
    const int id = TileReader::add(data);
    for (const auto& [cell, b] : bounds)
    {
        osg::ref_ptr<osg::PagedLOD> tile = new osg::PagedLOD;
        tile->setFileName(0, std::to_string(id) + "_" + std::to_string(cell.first) + "_" + std::to_string(cell.second) + ".osgreliefcitytile");
        tile->setRange(0, 0.0f, float(pageRange));
        tile->setCenterMode(osg::LOD::USER_DEFINED_CENTER);
        tile->setCenter(b.center());
        tile->setRadius(b.radius());
        root->addChild(tile.get());
        ++tiles;
    }
    tileData = data;
    return root;
}

std::vector<CameraPose> cityPath(const CityLayout& c, int frames)
{
    std::vector<CameraPose> path;
    const osg::BoundingBoxd& b = c.bounds;
    const osg::Vec3d from(b.xMin() - 60.0, b.yMin() - 60.0, 70.0);
    const osg::Vec3d to(b.xMin() + 0.55 * (b.xMax() - b.xMin()), b.yMin() + 0.45 * (b.yMax() - b.yMin()), 90.0);
    for (int k = 0; k < frames; ++k)
    {
        const double t = frames > 1 ? double(k) / (frames - 1) : 0.0;
        CameraPose p;
        p.eye = from + (to - from) * t;
        // Look ahead along the flight, turning a little, down to the ground 450 m ahead.
        const double a = osg::DegreesToRadians(35.0 + 20.0 * t);
        p.centre = osg::Vec3d(p.eye.x() + 450.0 * std::cos(a), p.eye.y() + 450.0 * std::sin(a), 0.0);
        path.push_back(p);
    }
    return path;
}

}
