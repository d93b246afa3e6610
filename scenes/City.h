// The procedural city of the LOD viewer and its benchmark (doc/design.md, Product and dependencies, Measurement): building
// archetypes with real facade geometry, a street grid, and placements of the archetypes, each a
// ReliefLOD sharing its archetype's mesh and baked imposter.
#ifndef OSGRELIEF_SCENES_CITY_H
#define OSGRELIEF_SCENES_CITY_H

#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefBaker>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>

#include <osg/BoundingBox>
#include <osg/Geode>
#include <osg/Group>
#include <osg/Program>

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace osgReliefScenes {

/** What one building archetype is made of. Everything that changes its geometry is here, so the
  * text of these fields (key()) identifies a bake. */
struct ArchetypeParams
{
    int index = 0;
    double width = 20.0, depth = 15.0; ///< footprint, metres (x, y)
    int floors = 6;
    double floorHeight = 3.2;
    double bayWidth = 3.5;     ///< window columns are about this wide
    double recess = 0.35;      ///< how deep windows sit behind the wall
    int balconyEvery = 0;      ///< balconies on the front every N floors (0: none)
    bool ledges = true;        ///< a band at every floor
    bool cornice = true;
    int roofUnits = 3;         ///< boxes of roof equipment
    bool waterTank = false;
    int setbackFloors = 0;     ///< upper part stepped back above this floor (0: none)
    float wall[3] = {0.8f, 0.75f, 0.68f};
    float trim[3] = {0.92f, 0.9f, 0.86f};
    float glass[3] = {0.25f, 0.32f, 0.4f};
    float roof[3] = {0.42f, 0.42f, 0.44f};

    double height() const;
    std::string key() const;
};

/** The archetype parameters of index i of a city seeded with `seed`: 20 varied kinds. */
ArchetypeParams archetypeParams(int index, unsigned seed = 1);

/** The archetype's mesh: one geometry, per-vertex colours and normals, its base centred on the
  * origin at z = 0. Between 5,000 and 50,000 triangles for every archetype archetypeParams makes. */
osg::ref_ptr<osg::Geode> buildArchetypeMesh(const ArchetypeParams& params);

/** Triangles in a mesh made by buildArchetypeMesh. */
unsigned countTriangles(const osg::Node& node);

struct Placement
{
    int archetype = 0;
    osg::Vec3d position;  ///< base centre
    double heading = 0.0; ///< radians about z
    double scale = 1.0;
    osg::Vec4 tint{1, 1, 1, 1};
    int tileX = 0, tileY = 0;
};

struct CityLayout
{
    std::vector<Placement> placements;
    osg::BoundingBoxd bounds;
    int blocksX = 0, blocksY = 0;
    double blockSizeX = 0.0, blockSizeY = 0.0, street = 0.0;
};

/** Blocks of 5 x 2 lots on a street grid, about square, holding `buildings` placements of
  * `archetypes` kinds (rotated by quarter turns and a little, scaled 0.85-1.15, recoloured). */
CityLayout layoutCity(int buildings, int archetypes, unsigned seed = 1);

/** Ground and streets of a layout. */
osg::ref_ptr<osg::Node> buildGround(const CityLayout& layout);

/** The program buildings' meshes are drawn with: per-vertex colour times osgRelief_tint, lit as
  * relief.frag lights the imposter (light 0 and the light model, ambient and diffuse, two-sided),
  * so that mesh and imposter agree. */
osg::ref_ptr<osg::Program> meshProgram();

/** Per-frame counts of what cull sent to draw. */
struct CityCounters
{
    std::atomic<long> meshes{0}, imposters{0}, triangles{0};
    void reset() { meshes = 0; imposters = 0; triangles = 0; }
};

/** A cull callback that counts one draw of what it sits on into `counters`: a mesh (with its
  * `triangles`) or an imposter. It nests: an existing cull callback is kept. */
osg::ref_ptr<osg::Callback> makeDrawCounter(std::shared_ptr<CityCounters> counters, bool mesh, long triangles);

struct CityOptions
{
    int buildings = 1000;
    int archetypes = 20;
    unsigned seed = 1;
    int depthResolution = 128;
    int colorResolution = 256;
    /** How each archetype is baked. box6 by default: buildings are box-like, the six views fitted
      * to the box see each facade head-on, and they draw in about 0.7 of the depth hull's time at
      * about 1 dB less (doc/design.md, "The city"); hull, cube6 and box for comparison. */
    osgRelief::BakeLayout layout = osgRelief::BakeLayout::Box6;
    int hullViews = 10;     ///< layout hull: 6, 10 or 18 views (osgRelief::BakeOptions::hullViews)
    int carveResolution = 512; ///< layout hull: the carve from this depth resolution up, 0 never (BakeOptions::carveResolution)
    std::string cacheDir;   ///< where bakes are kept between runs ("" = none)
    int jobs = 0;           ///< bake threads (0 = one per core)
    double threshold = 200.0;
    double crossFadeBand = 0.0;
    /** Split into tiles of tileBlocks x tileBlocks blocks, each an osg::PagedLOD loaded by the
      * DatabasePager within pageRange metres of the eye (0 = no paging). */
    int tileBlocks = 0;
    double pageRange = 1500.0;
    /** Progress of the bake: archetypes done (baked or from cache), total, from cache so far. */
    std::function<void(int, int, int)> progress;
};

struct Archetype
{
    ArchetypeParams params;
    osg::ref_ptr<osg::Geode> mesh;
    osg::ref_ptr<osgRelief::ReliefImposter> imposter;
    unsigned triangles = 0;
    bool fromCache = false;
};

struct City
{
    osg::ref_ptr<osg::Group> root;
    std::vector<Archetype> archetypes;
    CityLayout layout;
    std::vector<osg::ref_ptr<osgRelief::ReliefLOD>> lods; ///< every placement's (not paged ones)
    std::shared_ptr<CityCounters> counters = std::make_shared<CityCounters>();
    int baked = 0, cached = 0;
    double bakeSeconds = 0.0;
    std::string renderer;

    /** Paged cities: what the tile reader builds tiles from (held here, weakly by the reader). */
    std::shared_ptr<const void> tileData;

    /** Tint every building by what it shows (mesh red, imposter green), or back to its colours. */
    void setShowChoice(bool show);
};

/** Generates, bakes (or takes from the cache) and assembles the city. False with `error`. */
bool buildCity(const CityOptions& options, City& city, std::string& error);

/** Pages a scene as the paged city is paged: its parts (the children of the first group down
  * from the root with several) on a grid of tiles `tileSize` wide in x and y, each tile an
  * osg::PagedLOD that the DatabasePager loads within `pageRange` of the eye and expires when out
  * of range. The parts are held in memory (in `tileData`, which must outlive the scene) and the
  * tiles made from them on demand; `tiles` gets their count. Null for a null scene or sizes that
  * are not positive. */
osg::ref_ptr<osg::Group> pageScene(osg::Node* scene, double tileSize, double pageRange, std::shared_ptr<const void>& tileData,
                                   int& tiles);

/** A camera path over a layout: a low flight along the streets, looking ahead and down. */
struct CameraPose
{
    osg::Vec3d eye, centre, up{0, 0, 1};
};
std::vector<CameraPose> cityPath(const CityLayout& layout, int frames);

}

#endif
