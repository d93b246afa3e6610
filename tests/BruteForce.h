// Test oracles: definitions checked by dense sampling, independent of the library's algorithms.
#ifndef OSGRELIEF_TESTS_BRUTEFORCE_H
#define OSGRELIEF_TESTS_BRUTEFORCE_H

#include <osgRelief/Heightfield>
#include <osgRelief/Intersection>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace bruteforce {

constexpr double kInf = std::numeric_limits<double>::infinity();

// g(t) = w - h in texel space, sampled through Heightfield::sample only.
inline double gap(const osgRelief::Heightfield& f, const osgRelief::Ray& r, double t)
{
    const glm::dvec3 p = r.at(t);
    return p.z - f.sample(p.x * f.width() - 0.5, p.y * f.height() - 0.5);
}

/** First t at which the ray is at or below the surface, by marching samplesPerTexel samples per
  * texel of horizontal travel and bisecting the first bracket; +inf when none (or on the base). */
inline double firstHit(const osgRelief::Heightfield& f, const osgRelief::Ray& r, int samplesPerTexel)
{
    double t0, t1;
    if (!osgRelief::clipToUnitBox(r, t0, t1)) return kInf;
    const double travel = std::fabs(r.direction.x * f.width()) * (t1 - t0) + std::fabs(r.direction.y * f.height()) * (t1 - t0);
    const long n = long(std::ceil(travel * samplesPerTexel)) + 64;
    double prevT = t0;
    double t = kInf;
    if (gap(f, r, t0) <= 0.0) t = t0;
    for (long k = 1; k <= n && t == kInf; ++k)
    {
        const double tk = k == n ? t1 : t0 + (t1 - t0) * double(k) / double(n);
        if (gap(f, r, tk) <= 0.0)
        {
            double lo = prevT, hi = tk;
            for (int b = 0; b < 60; ++b)
            {
                const double mid = 0.5 * (lo + hi);
                if (gap(f, r, mid) <= 0.0) hi = mid; else lo = mid;
            }
            t = hi;
        }
        prevT = tk;
    }
    if (t == kInf || !(r.at(t).z > osgRelief::kGroundHeight)) return kInf;
    return t;
}

/** Distance between two points of the ray in texel units: x, y in texels, w in max(W, H) texels. */
inline double texelDistance(const osgRelief::Heightfield& f, const osgRelief::Ray& r, double ta, double tb)
{
    const glm::dvec3 d = r.direction * (tb - ta);
    const double s = std::max(f.width(), f.height());
    return glm::length(glm::dvec3(d.x * f.width(), d.y * f.height(), d.z * s));
}

/** Deepest dip of the ray below the surface near t (min of g over +-half a texel), for telling a
  * graze from a real crossing. */
inline double deepestDip(const osgRelief::Heightfield& f, const osgRelief::Ray& r, double t)
{
    const double len = std::max(1e-12, std::hypot(r.direction.x * f.width(), r.direction.y * f.height()));
    const double span = 0.5 / len;
    double m = kInf;
    for (int k = -2000; k <= 2000; ++k) m = std::min(m, gap(f, r, t + span * k / 2000.0));
    return m;
}

}

#endif
