// Internal to libosgRelief: a ray in texel space and the exact per-cell root, shared by the
// methods that step over bilinear cells (analytic, robust, maxmip).
#ifndef OSGRELIEF_TEXELSPACE_H
#define OSGRELIEF_TEXELSPACE_H

#include <osgRelief/Heightfield>
#include <osgRelief/Intersection>

#include <cmath>
#include <limits>

namespace osgRelief {
namespace detail {

constexpr double kInf = std::numeric_limits<double>::infinity();

/** A normalized ray in texel coordinates: x = u*W - 0.5, y = v*H - 0.5, w unchanged; t is the
  * same parameter as the normalized ray's. */
struct TexelRay
{
    double ox, oy, ow;
    double dx, dy, dw;

    TexelRay(const Heightfield& f, const Ray& r)
        : ox(r.origin.x * f.width() - 0.5), oy(r.origin.y * f.height() - 0.5), ow(r.origin.z),
          dx(r.direction.x * f.width()), dy(r.direction.y * f.height()), dw(r.direction.z) {}

    double x(double t) const { return ox + t * dx; }
    double y(double t) const { return oy + t * dy; }
    double w(double t) const { return ow + t * dw; }
};

/** t at which coordinate o + t*d reaches c; +inf when d is 0 or -0 (never, or always, there). */
inline double crossingT(double o, double d, double c)
{
    return d == 0.0 ? kInf : (c - o) / d;
}

/** Index of the unit cell [k, k+1] the ray occupies just after coordinate value c, going in
  * direction d: floor, except on an exact boundary going backwards. */
inline int cellIndexAhead(double c, double d)
{
    double f = std::floor(c);
    if (d < 0.0 && f == c) f -= 1.0;
    return int(f);
}

/** Height g(t) = w(t) - h(x(t), y(t)): above the surface when positive. */
inline double gap(const Heightfield& f, const TexelRay& r, double t)
{
    return r.w(t) - f.sample(r.x(t), r.y(t));
}

/** First t in [ta, tb] at which the ray is at or below the bilinear patch of cell (cx, cy)
  * (corners clamped into the grid). Returns +inf when there is none; sets gEnd to g(tb). */
double cellFirstRoot(const Heightfield& f, const TexelRay& r, int cx, int cy, double ta, double tb, double& gEnd);

/** Exact first hit on [ta, tb] by walking bilinear cells; one fetch per cell. Returns +inf when
  * none. Adds to fetches and iterations; sets exhausted if the walk hit its bound. */
double analyticSegment(const Heightfield& f, const TexelRay& r, double ta, double tb,
                       int& fetches, int& iterations, bool& exhausted, int bound);

/** Fills a Hit for parameter t (a miss if t is not finite or the hit is on the empty base). */
void finishHit(Hit& hit, const Ray& ray, double t);

}
}

#endif
