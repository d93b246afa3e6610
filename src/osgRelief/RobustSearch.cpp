#include <osgRelief/Intersection>
#include <osgRelief/SafetyRadius>

#include "TexelSpace.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace osgRelief {

using detail::kInf;

Hit intersectRobust(const Heightfield& field, const SafetyRadius& radius, const Ray& ray, const RobustParams& params)
{
    if (radius.width() != field.width() || radius.height() != field.height())
    {
        std::ostringstream msg;
        msg << "osgRelief::intersectRobust: safety radius is " << radius.width() << "x" << radius.height()
            << " but the heightfield is " << field.width() << "x" << field.height();
        throw std::invalid_argument(msg.str());
    }
    Hit hit;
    double t0, t1;
    if (!clipToUnitBox(ray, t0, t1)) return hit;
    const detail::TexelRay r(field, ray);
    const int bound = iterationBound(field);

    const bool xMajor = std::fabs(r.dx) >= std::fabs(r.dy);
    const double om = xMajor ? r.ox : r.oy, dm = xMajor ? r.dx : r.dy;
    const double on = xMajor ? r.oy : r.ox, dn = xMajor ? r.dy : r.dx;
    const int sign = dm > 0.0 ? 1 : -1;
    const int majorSize = xMajor ? field.width() : field.height();
    const int minorSize = xMajor ? field.height() : field.width();

    auto finishExact = [&](double ta, double tb) {
        const double t = detail::analyticSegment(field, r, ta, tb, hit.fetches, hit.iterations, hit.exhausted, bound);
        detail::finishHit(hit, ray, t);
        return hit;
    };

    // Rays with no major-axis motion (vertical) or that reach no centreline: exact over the few cells.
    if (dm == 0.0) return finishExact(t0, t1);
    const double m0 = om + t0 * dm;
    double c = sign > 0 ? std::floor(m0) + 1.0 : std::ceil(m0) - 1.0;
    double t = detail::crossingT(om, dm, c);
    if (!(t < t1)) return finishExact(t0, t1);

    // From the entry to the first centreline: exact, so the walk starts on a centreline, above.
    {
        const double root = detail::analyticSegment(field, r, t0, t, hit.fetches, hit.iterations, hit.exhausted, bound);
        if (root < kInf) { detail::finishHit(hit, ray, root); return hit; }
    }

    double gAt = detail::gap(field, r, t);
    for (int n = 0; n < bound; ++n)
    {
        ++hit.iterations;
        // The one packed texel of this step: heights at both ends of the centreline segment the
        // ray stands on, and their common radius.
        ++hit.fetches;
        const int ci = std::clamp(int(c), 0, majorSize - 1);
        const int cj = std::clamp(int(std::floor(on + t * dn)), 0, minorSize - 1);
        int step = xMajor ? radius.packedAt(ci, cj) : radius.packedAt(cj, ci);
        if (step == 0)
        {
            if (params.zeroRadius == ZeroRadius::ClampToOne)
                step = 1;
            else
            {
                const double cn = c + sign;
                const double tn = std::min(detail::crossingT(om, dm, cn), t1);
                const double root = detail::analyticSegment(field, r, t, tn, hit.fetches, hit.iterations, hit.exhausted, bound);
                if (root < kInf) { detail::finishHit(hit, ray, root); return hit; }
                if (tn >= t1) return hit;
                c = cn;
                t = tn;
                gAt = detail::gap(field, r, t);
                continue;
            }
        }
        const double cn = c + sign * step;
        double tn = detail::crossingT(om, dm, cn);
        const bool atExit = !(tn < t1);
        if (atExit) tn = t1;
        const double g = detail::gap(field, r, tn);
        if (g <= 0.0)
        {
            // Below: the radius guarantees one crossing in (t, tn]. Bisect, then the secant.
            double lo = t, hi = tn, gLo = gAt, gHi = g;
            for (int k = 0; k < params.maxBinarySteps && (hi - lo) * std::fabs(dm) > params.binaryTolerance; ++k)
            {
                const double mid = 0.5 * (lo + hi);
                const double gm = detail::gap(field, r, mid);
                ++hit.fetches;
                ++hit.iterations;
                if (gm <= 0.0) { hi = mid; gHi = gm; } else { lo = mid; gLo = gm; }
            }
            const double tHit = gLo > gHi ? lo + (hi - lo) * gLo / (gLo - gHi) : hi;
            detail::finishHit(hit, ray, tHit);
            return hit;
        }
        if (atExit) return hit;
        c = cn;
        t = tn;
        gAt = g;
    }
    hit.exhausted = true;
    return hit;
}

}
