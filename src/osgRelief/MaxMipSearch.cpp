#include <osgRelief/Intersection>
#include <osgRelief/MinMaxPyramid>

#include "TexelSpace.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace osgRelief {

using detail::kInf;

Hit intersectMaxMip(const Heightfield& field, const MinMaxPyramid& pyramid, const Ray& ray)
{
    if (pyramid.nodesX(0) != field.width() + 1 || pyramid.nodesY(0) != field.height() + 1)
    {
        std::ostringstream msg;
        msg << "osgRelief::intersectMaxMip: pyramid base is " << pyramid.nodesX(0) << "x" << pyramid.nodesY(0)
            << " cells but the heightfield needs " << field.width() + 1 << "x" << field.height() + 1;
        throw std::invalid_argument(msg.str());
    }
    Hit hit;
    double t0, t1;
    if (!clipToUnitBox(ray, t0, t1)) return hit;
    const detail::TexelRay r(field, ray);
    // Pyramid index space: cell cx sits at X = cx + 1, so node (L, i) covers X in [i 2^L, (i+1) 2^L].
    const double OX = r.ox + 1.0, OY = r.oy + 1.0;
    const int top = pyramid.levels() - 1;
    const int sx = r.dx > 0.0 ? 1 : -1, sy = r.dy > 0.0 ? 1 : -1;

    int level = top, nx = 0, ny = 0;
    double t = t0;
    // Loops: each node is entered at most once per level on the way down, plus ascents.
    const int bound = iterationBound(field) * (top + 2);
    for (int n = 0; n < bound; ++n)
    {
        ++hit.iterations;
        const double size = double(1 << level);
        const double exitX = r.dx == 0.0 ? kInf : detail::crossingT(OX, r.dx, (r.dx > 0.0 ? nx + 1 : nx) * size);
        const double exitY = r.dy == 0.0 ? kInf : detail::crossingT(OY, r.dy, (r.dy > 0.0 ? ny + 1 : ny) * size);
        const double tEnd = std::min({exitX, exitY, t1});

        ++hit.fetches;
        const double top_h = pyramid.maxAt(level, nx, ny);
        const double wMin = std::min(r.w(t), r.w(std::max(t, tEnd)));
        bool advance = wMin > top_h;
        if (!advance && level == 0)
        {
            double gEnd;
            ++hit.fetches;
            const double root = detail::cellFirstRoot(field, r, nx - 1, ny - 1, t, std::max(t, tEnd), gEnd);
            if (root < kInf) { detail::finishHit(hit, ray, root); return hit; }
            advance = true;
        }
        if (!advance)
        {
            // Descend into the child that holds the ray at t.
            --level;
            const double childSize = double(1 << level);
            auto child = [&](double o, double d, int parent) {
                const int c = int(std::floor((o + t * d) / childSize));
                return std::clamp(c, 2 * parent, 2 * parent + 1);
            };
            const int cx = child(OX, r.dx, nx), cy = child(OY, r.dy, ny);
            nx = std::min(cx, pyramid.nodesX(level) - 1);
            ny = std::min(cy, pyramid.nodesY(level) - 1);
            continue;
        }
        if (tEnd >= t1) return hit;
        // Step to the neighbour across the face the ray leaves by, then climb one level if that
        // crossed a parent boundary (the usual stackless ascent).
        const int px = nx >> 1, py = ny >> 1;
        if (exitX <= exitY) nx += sx;
        if (exitY <= exitX) ny += sy;
        t = tEnd;
        if (nx < 0 || ny < 0 || nx >= pyramid.nodesX(level) || ny >= pyramid.nodesY(level)) return hit;
        if (level < top && ((nx >> 1) != px || (ny >> 1) != py))
        {
            ++level;
            nx >>= 1;
            ny >>= 1;
        }
    }
    hit.exhausted = true;
    return hit;
}

}
