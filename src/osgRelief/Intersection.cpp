#include "ShaderConstants.h"
#include <osgRelief/Intersection>

#include "TexelSpace.h"

#include <algorithm>
#include <cmath>

namespace osgRelief {

using detail::kInf;
using detail::TexelRay;

const char* methodName(Method method)
{
    switch (method)
    {
        case Method::Binary: return "binary";
        case Method::Exact: return "exact";
        case Method::Robust: return "robust";
        case Method::Analytic: return "analytic";
        case Method::MaxMip: return "maxmip";
    }
    return "unknown";
}

bool parseMethod(const std::string& name, Method& method)
{
    for (Method m : {Method::Binary, Method::Exact, Method::Robust, Method::Analytic, Method::MaxMip})
        if (name == methodName(m)) { method = m; return true; }
    return false;
}

int iterationBound(const Heightfield& field)
{
    // A ray crosses at most W + H + 2 cells or centrelines; the rest is slack for ties.
    return 2 * (field.width() + field.height()) + detail::kIterationSlack;
}

bool clipToUnitBox(const Ray& ray, double& tEnter, double& tExit, double tMin)
{
    // A zero direction is no ray: it would stay at its origin for every t.
    if (ray.direction.x == 0.0 && ray.direction.y == 0.0 && ray.direction.z == 0.0) return false;
    double t0 = tMin, t1 = kInf;
    for (int a = 0; a < 3; ++a)
    {
        const double o = ray.origin[a], d = ray.direction[a];
        if (!std::isfinite(o) || !std::isfinite(d)) return false;
        if (d == 0.0)
        {
            // Parallel to the slab (0 or -0 alike): inside for every t, or never.
            if (o < 0.0 || o > 1.0) return false;
            continue;
        }
        double ta = (0.0 - o) / d, tb = (1.0 - o) / d;
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    if (!(t0 <= t1)) return false;
    tEnter = t0;
    tExit = t1;
    return true;
}

namespace detail {

double cellFirstRoot(const Heightfield& f, const TexelRay& r, int cx, int cy, double ta, double tb, double& gEnd)
{
    const double h00 = f.clampedAt(cx, cy), h10 = f.clampedAt(cx + 1, cy);
    const double h01 = f.clampedAt(cx, cy + 1), h11 = f.clampedAt(cx + 1, cy + 1);
    const double a = h10 - h00, b = h01 - h00, c = h00 - h10 - h01 + h11;
    const double fx0 = r.x(ta) - cx, fy0 = r.y(ta) - cy, w0 = r.w(ta);
    // g(s) = w - h along the ray, s = t - ta: a quadratic, because h is bilinear.
    const double C = w0 - (h00 + a * fx0 + b * fy0 + c * fx0 * fy0);
    const double B = r.dw - (a * r.dx + b * r.dy + c * (fx0 * r.dy + fy0 * r.dx));
    const double A = -c * r.dx * r.dy;
    const double L = tb - ta;
    gEnd = C + L * (B + L * A);
    if (C <= 0.0) return ta;

    double s = kInf;
    if (A == 0.0)
    {
        if (B < 0.0) s = -C / B;
    }
    else
    {
        const double D = B * B - 4.0 * A * C;
        if (D >= 0.0)
        {
            // Numerically stable pair of roots; the product r1*r2 = C/A.
            const double q = -0.5 * (B + std::copysign(std::sqrt(D), B));
            const double r1 = q / A;
            const double r2 = q != 0.0 ? C / q : kInf;
            if (r1 > 0.0) s = std::min(s, r1);
            if (r2 > 0.0) s = std::min(s, r2);
        }
    }
    if (s <= L) return ta + s;
    // The root was rounded just past the cell; the next cell starts at or below the surface.
    if (gEnd <= 0.0) return tb;
    return kInf;
}

double analyticSegment(const Heightfield& f, const TexelRay& r, double ta, double tb,
                       int& fetches, int& iterations, bool& exhausted, int bound)
{
    int cx = std::clamp(cellIndexAhead(r.x(ta), r.dx), -1, f.width() - 1);
    int cy = std::clamp(cellIndexAhead(r.y(ta), r.dy), -1, f.height() - 1);
    const int sx = r.dx > 0.0 ? 1 : -1, sy = r.dy > 0.0 ? 1 : -1;
    auto nextX = [&](int c) { return r.dx == 0.0 ? kInf : crossingT(r.ox, r.dx, r.dx > 0.0 ? c + 1 : c); };
    auto nextY = [&](int c) { return r.dy == 0.0 ? kInf : crossingT(r.oy, r.dy, r.dy > 0.0 ? c + 1 : c); };
    double tMaxX = nextX(cx), tMaxY = nextY(cy);
    double t = ta;
    for (int n = 0; n < bound; ++n)
    {
        const double tEnd = std::min({tMaxX, tMaxY, tb});
        double gEnd;
        ++fetches;
        ++iterations;
        const double root = cellFirstRoot(f, r, cx, cy, t, std::max(t, tEnd), gEnd);
        if (root < kInf) return root;
        if (tEnd >= tb) return kInf;
        const bool stepX = tMaxX <= tMaxY, stepY = tMaxY <= tMaxX;
        if (stepX) { cx += sx; tMaxX = nextX(cx); }
        if (stepY) { cy += sy; tMaxY = nextY(cy); }
        t = tEnd;
    }
    exhausted = true;
    return kInf;
}

void finishHit(Hit& hit, const Ray& ray, double t)
{
    hit.hit = false;
    if (!(t < kInf)) return;
    const glm::dvec3 p = ray.at(t);
    if (!(p.z > kGroundHeight)) return;
    hit.hit = true;
    hit.t = t;
    hit.uvw = p;
}

}

Hit intersectAnalytic(const Heightfield& field, const Ray& ray)
{
    Hit hit;
    double t0, t1;
    if (!clipToUnitBox(ray, t0, t1)) return hit;
    const TexelRay r(field, ray);
    const double t = detail::analyticSegment(field, r, t0, t1, hit.fetches, hit.iterations, hit.exhausted,
                                             iterationBound(field));
    detail::finishHit(hit, ray, t);
    return hit;
}

Hit intersectExact(const Heightfield& field, const Ray& ray)
{
    Hit hit;
    double t0, t1;
    if (!clipToUnitBox(ray, t0, t1)) return hit;
    const TexelRay r(field, ray);

    // Integer index of the next centreline ahead on each axis.
    auto firstAhead = [](double c, double d) { return d > 0.0 ? std::floor(c) + 1.0 : std::ceil(c) - 1.0; };
    double kx = firstAhead(r.x(t0), r.dx), ky = firstAhead(r.y(t0), r.dy);
    const double sx = r.dx > 0.0 ? 1.0 : -1.0, sy = r.dy > 0.0 ? 1.0 : -1.0;
    double tMaxX = detail::crossingT(r.ox, r.dx, kx), tMaxY = detail::crossingT(r.oy, r.dy, ky);

    double t = t0;
    double gPrev = detail::gap(field, r, t);
    ++hit.fetches;
    double tHit = kInf;
    if (gPrev <= 0.0) tHit = t;
    const int bound = iterationBound(field);
    for (int n = 0; tHit == kInf; ++n)
    {
        if (n >= bound) { hit.exhausted = true; break; }
        ++hit.iterations;
        const double tn = std::min({tMaxX, tMaxY, t1});
        const double g = detail::gap(field, r, tn);
        ++hit.fetches;
        if (g <= 0.0)
        {
            // Linear in between (the method's assumption): the secant root.
            tHit = gPrev > g ? t + (tn - t) * gPrev / (gPrev - g) : t;
            break;
        }
        if (tn >= t1) break;
        const bool stepX = tMaxX <= tMaxY, stepY = tMaxY <= tMaxX;
        if (stepX) { kx += sx; tMaxX = detail::crossingT(r.ox, r.dx, kx); }
        if (stepY) { ky += sy; tMaxY = detail::crossingT(r.oy, r.dy, ky); }
        t = tn;
        gPrev = g;
    }
    detail::finishHit(hit, ray, tHit);
    return hit;
}

Hit intersectBinary(const Heightfield& field, const Ray& ray, const BinaryParams& params)
{
    Hit hit;
    double t0, t1;
    if (!clipToUnitBox(ray, t0, t1)) return hit;
    const TexelRay r(field, ray);
    const int linear = std::clamp(params.linearSteps, 1, 4096);
    const int binary = std::clamp(params.binarySteps, 0, 64);
    const double dt = (t1 - t0) / linear;

    double lo = t0, hi = kInf;
    for (int k = 1; k <= linear; ++k)
    {
        const double t = k == linear ? t1 : t0 + k * dt;
        ++hit.iterations;
        ++hit.fetches;
        if (detail::gap(field, r, t) <= 0.0) { hi = t; break; }
        lo = t;
    }
    if (hi == kInf) return hit;
    for (int k = 0; k < binary; ++k)
    {
        const double mid = 0.5 * (lo + hi);
        ++hit.iterations;
        ++hit.fetches;
        if (detail::gap(field, r, mid) <= 0.0) hi = mid; else lo = mid;
    }
    detail::finishHit(hit, ray, 0.5 * (lo + hi));
    return hit;
}

}
