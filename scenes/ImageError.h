// Image error of a rendering against a reference (doc/design.md, Measurement), rendered headless:
// coverage mismatch, depth error relative to the bounding-box diagonal, colour PSNR, miss rate;
// and frame time. Shared by the report (osgreliefbench) and the image-error tests.
#ifndef OSGRELIEF_SCENES_IMAGEERROR_H
#define OSGRELIEF_SCENES_IMAGEERROR_H

#include <osgRelief/HeadlessContext>

#include <osg/BoundingSphere>
#include <osg/Group>
#include <osgViewer/Viewer>

#include <vector>

namespace osgReliefScenes {

struct Shot
{
    std::vector<float> rgb; ///< linear RGB, 0 where uncovered, rows from the bottom
    std::vector<float> depth; ///< window depth, 1 where uncovered
    int width = 0, height = 0;
    bool covered(std::size_t i) const { return depth[i] < 1.0f; }
};

struct ImageMetrics
{
    double coverageMismatch = 0; ///< pixels covered by exactly one, over pixels covered by either
    double depthMean = 0, depthMax = 0; ///< |distance difference| where both cover, over the diagonal
    double psnr = 0; ///< dB, RGB over every pixel, peak 1 (infinite when identical)
    double missRate = 0; ///< reference-covered pixels the other leaves uncovered, over the former
};

/** An FBO camera (float colour and depth) on its own headless window, looking at a bounding
  * sphere from a polar angle (0 = straight down, 90 = horizontal) at azimuth 35 degrees. */
class ErrorCamera
{
public:
    ErrorCamera(osgRelief::HeadlessContext* ctx, int width, int height);

    /** Eye on the sphere's centre at `distance` radii, vertical field of view `fovDeg`. */
    void aim(const osg::BoundingSphere& sphere, double angleDeg, double distance = 3.0, double fovDeg = 40.0);

    Shot shoot(osg::Node* node);

    /** Median wall time in ms of `frames` frames of `node` (after one warm-up frame), the
      * float read-back included. */
    double time(osg::Node* node, int frames);

    ImageMetrics compare(const Shot& reference, const Shot& other, double diagonal) const;

    osgViewer::Viewer& viewer() { return _viewer; }

private:
    /** Eye distance of a pixel's window depth, with `toWorld` the inverse view-projection. */
    double distance(const osg::Matrixd& toWorld, const osg::Vec3d& eye, int x, int y, float depth) const;

    osgViewer::Viewer _viewer;
    osg::ref_ptr<osg::Image> _color, _depth;
    osg::ref_ptr<osg::Group> _root;
    osg::Matrixd _view, _projection;
    int _w, _h;
};

}

#endif
