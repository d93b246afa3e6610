// The baker's copy of a scene (internal): what each drawable looks like under OSG's fixed-function
// pipeline (material, colour mode, lighting, texture and its mode, alpha test, blending), tagged on
// the drawable as uniforms for the bake shader, and the materials the asset keeps
// (doc/design.md, "Shading").
#ifndef OSGRELIEF_BAKESCENE_H
#define OSGRELIEF_BAKESCENE_H

#include <osgRelief/ReliefAsset>

#include <osg/Node>
#include <osg/Geometry>
#include <osg/Program>

#include <string>
#include <vector>

namespace osgRelief {
namespace detail {

struct BakeScene
{
    osg::ref_ptr<osg::Node> graph; ///< a deep copy of the node, tagged
    std::vector<ReliefMaterial> materials; ///< what the drawables' material indices name
    bool vertexColors = false; ///< some drawable has a colour array the pipeline uses
    bool allBlended = true; ///< every drawable is blended (a glass): keep faint parts too
    std::vector<std::string> notes; ///< what the copy drops or approximates, for the report
    /** What a hull view's lines-and-points pass also draws, with bakeThinProgram: `graph`'s
      * cut-outs alone (texture alpha tested or blended), their polygons as triangles, without
      * lines or points; the state sets and arrays are graph's. */
    osg::ref_ptr<osg::Node> thinGraph; ///< null where there is no cut-out
    /** What the points pass also draws: the geometries that draw lines, their vertices as
      * points (a line seen end-on draws nothing); null where nothing draws lines. */
    osg::ref_ptr<osg::Node> lineEnds;
    /** What the colour pass draws again for the vertex normals (bakeVertexNormalsProgram):
      * `graph`'s polygons as one list of triangles per geometry; and `graph`'s lines and points
      * alone, drawn with bakeProgram (they name no triangle). Made only where some triangle's
      * vertex normals disagree (else null): the mesh is then lit per vertex in a way per-pixel
      * lighting of the interpolated normal is not (doc/design.md, "Lit as the mesh is lit, per
      * vertex"). */
    osg::ref_ptr<osg::Node> triangleGraph, lineGraph;
    bool cutOuts = false; ///< some drawable is a cut-out
    bool culledFaces = false; ///< some drawable culls faces (GL_CULL_FACE): hidden twins of materials
};

/** Copies `node` (the original is left as it was), drops non-finite triangles when
  * `dropNonFinite`, and tags every drawable with its fixed-function appearance. */
BakeScene prepareBakeScene(osg::Node* node, bool dropNonFinite);

/** The bake shader: uniform osgRelief_pass 0 writes the world normal as fixed function lights with
  * it (interpolated, not normalized: a zero normal stays zero), 1 writes texture 0's
  * colour (target 0), the vertex colour with the material index (target 1) and the normal
  * (target 2). Fragments the
  * mesh would not draw (alpha test), and blended ones below osgRelief_blendThreshold opacity
  * (seen through), are discarded in both. */
osg::ref_ptr<osg::Program> bakeProgram();

/** The bake shader of a hull view's lines-and-points pass (BakeScene::thinGraph): bakeProgram's
  * with a geometry stage (shaders/bake_thin.geom) that marks the triangles whose footprint is
  * under two samples across; their texture alpha is the largest along the line of their points
  * in the sample. */
osg::ref_ptr<osg::Program> bakeThinProgram();

/** The bake shader of the vertex-normal pass (BakeScene::triangleGraph, osgRelief_pass 2): bakeProgram's
  * with a geometry stage (shaders/bake_vertex.geom) that hands each fragment its triangle's three
  * vertex normals (targets 0 to 2, xyz) and its barycentric weights of the first two (targets 0
  * and 1, w); target 2's w is 1 where a triangle was drawn. */
osg::ref_ptr<osg::Program> bakeVertexNormalsProgram();

}
}

#endif
