#include <osgRelief/SafetyRadius>
#include <osgRelief/Heightfield>
#include <osgRelief/MinMaxPyramid>

#include "Parallel.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace osgRelief {

SafetyRadius::SafetyRadius(int width, int height, double epsilon)
    : _width(width), _height(height), _epsilon(epsilon)
{
    if (width < 1 || height < 1)
    {
        std::ostringstream msg;
        msg << "osgRelief::SafetyRadius: size " << width << "x" << height << " is invalid";
        throw std::invalid_argument(msg.str());
    }
    _radius.assign(std::size_t(width) * height, 0);
}

int SafetyRadius::packedAt(int i, int j) const
{
    auto r = [this](int a, int b) {
        return at(std::clamp(a, 0, _width - 1), std::clamp(b, 0, _height - 1));
    };
    return std::min({r(i, j), r(i + 1, j), r(i, j + 1)});
}

namespace {

// One stretch of major-axis travel [sLo, sHi] from p, and A = (max height over the region the
// rays of one wedge can reach there) - epsilon.
struct Bin
{
    double A, sLo, sHi;
};

// Bins are 1 texel long up to 8 texels from p, then grow with distance so a texel costs
// O(log r) bounds; a longer bin only loosens the bound, it never breaks the guarantee.
int binLength(int sLo)
{
    int p = 1;
    while (p * 8 <= sLo) p *= 2;
    return p;
}

// Can a line be at or above P at p (s = 0), below A at some s_a in bin a, and above B at some
// s_b > s_a in bin b? That is: s_b (A - P) > s_a (B - P) for some such pair.
bool violates(const Bin& a, double B, double sbLo, double sbHi, double P, bool sameBin)
{
    const double alpha = a.A - P, beta = B - P;
    if (alpha > 0.0)
    {
        if (beta <= 0.0) return true;
        return a.sLo * beta < sbHi * alpha;
    }
    if (beta >= 0.0) return false;
    // Both negative: need s_a / s_b > alpha / beta; the supremum of s_a / s_b is 1 within one
    // bin (s_a < s_b) and sHi(a) / sLo(b) across bins.
    const double ratio = sameBin ? 1.0 : a.sHi / sbLo;
    return ratio * -beta > -alpha;
}

// A plane h = gx x + gy y subtracted from the surface. Any line minus a plane is still a line
// along a ray, so "above, more than epsilon below, above again" means the same for the residual
// surface as for the surface; bounding the residual of a good local plane is much tighter on
// smooth slopes, and the flat plane is best over flat ground with cliffs.
struct Plane
{
    double gx = 0.0, gy = 0.0;
    double at(double x, double y) const { return gx * x + gy * y; }
};

// Bounds of the residual surface over a rectangle of texel coordinates, for each of N planes
// (the flat one and a block's own slope share their regions: one pass over the heights serves
// both; `active`: the planes still walked, the others' bounds are not wanted). A bilinear patch minus a plane is still bilinear, hence linear along each axis: over a
// sub-rectangle of one cell its extremes are at the sub-rectangle's corners. Small regions get
// exact bounds that way, large ones the pyramid's (looser) ones.
template <int N>
void regionBound(const Heightfield& f, const MinMaxPyramid& pyr, const Plane (&plane)[N], const bool (&active)[N], double x0,
                 double x1, double y0, double y1, double (&lo)[N], double (&hi)[N])
{
    x0 = std::clamp(x0, -1.0, double(f.width()));
    x1 = std::clamp(x1, -1.0, double(f.width()));
    y0 = std::clamp(y0, -1.0, double(f.height()));
    y1 = std::clamp(y1, -1.0, double(f.height()));
    const int cx0 = int(std::floor(x0)), cy0 = int(std::floor(y0));
    const int cx1 = std::max(cx0, int(std::ceil(x1)) - 1), cy1 = std::max(cy0, int(std::ceil(y1)) - 1);
    if ((cx1 - cx0 + 1) * (cy1 - cy0 + 1) > 12)
    {
        float l, h;
        pyr.bound(x0, x1, y0, y1, l, h);
        for (int n = 0; n < N; ++n)
        {
            const double p0 = plane[n].at(x0, y0), p1 = plane[n].at(x1, y0), p2 = plane[n].at(x0, y1), p3 = plane[n].at(x1, y1);
            lo[n] = l - std::max({p0, p1, p2, p3});
            hi[n] = h - std::min({p0, p1, p2, p3});
        }
        return;
    }
    for (int n = 0; n < N; ++n)
    {
        lo[n] = 2.0;
        hi[n] = -1.0;
    }
    if (x0 == std::floor(x0) && x1 == std::floor(x1))
    {
        // Whole cells across (the walks' stretches are whole texels): neighbouring cells share
        // their x ends, so each grid column's two values are taken once, not twice.
        const int last = x1 > x0 ? cx1 + 1 : cx0;
        const int W = f.width(), H = f.height();
        const float* data = f.data().data();
        for (int cy = cy0; cy <= cy1; ++cy)
        {
            const double ay = std::max(y0, double(cy)) - cy, by = std::min(y1, double(cy + 1)) - cy;
            const double Y0 = cy + ay, Y1 = cy + by;
            const float* row0 = data + std::size_t(std::clamp(cy, 0, H - 1)) * W;
            const float* row1 = data + std::size_t(std::clamp(cy + 1, 0, H - 1)) * W;
            double p0[N], p1[N];
            for (int n = 0; n < N; ++n)
            {
                p0[n] = plane[n].gy * Y0;
                p1[n] = plane[n].gy * Y1;
            }
            for (int x = cx0; x <= last; ++x)
            {
                const int xc = std::clamp(x, 0, W - 1);
                const double h0 = row0[xc], d = row1[xc] - h0;
                const double s0 = h0 + d * ay, s1 = h0 + d * by;
                for (int n = 0; n < N; ++n)
                {
                    if (!active[n]) continue;
                    const double px = plane[n].gx * x;
                    const double v0 = s0 - (px + p0[n]), v1 = s1 - (px + p1[n]);
                    lo[n] = std::min(std::min(lo[n], v0), v1);
                    hi[n] = std::max(std::max(hi[n], v0), v1);
                }
            }
        }
        return;
    }
    for (int cy = cy0; cy <= cy1; ++cy)
        for (int cx = cx0; cx <= cx1; ++cx)
        {
            const double h00 = f.clampedAt(cx, cy), h10 = f.clampedAt(cx + 1, cy);
            const double h01 = f.clampedAt(cx, cy + 1), h11 = f.clampedAt(cx + 1, cy + 1);
            const double ax = std::max(x0, double(cx)) - cx, bx = std::min(x1, double(cx + 1)) - cx;
            const double ay = std::max(y0, double(cy)) - cy, by = std::min(y1, double(cy + 1)) - cy;
            // Along y at the two x ends of the sub-rectangle, then at its two y ends.
            const double e0 = h00 + (h10 - h00) * ax, e1 = h00 + (h10 - h00) * bx;
            const double f0 = h01 + (h11 - h01) * ax, f1 = h01 + (h11 - h01) * bx;
            const double X0 = cx + ax, X1 = cx + bx, Y0 = cy + ay, Y1 = cy + by;
            for (int n = 0; n < N; ++n)
                for (double v : {e0 + (f0 - e0) * ay - plane[n].at(X0, Y0), e0 + (f0 - e0) * by - plane[n].at(X0, Y1),
                                 e1 + (f1 - e1) * ay - plane[n].at(X1, Y0), e1 + (f1 - e1) * by - plane[n].at(X1, Y1)})
                {
                    lo[n] = std::min(lo[n], v);
                    hi[n] = std::max(hi[n], v);
                }
        }
}

// Lowest surface point on the centreline segments x = i, |y - j| <= 1/2 of a block of texels.
// The residual is linear along each segment, so its minimum is at an end or the centre.
double lowestStart(const Heightfield& f, const Plane& plane, int i0, int i1, int j0, int j1)
{
    double P = std::numeric_limits<double>::infinity();
    for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i)
        {
            const double hc = f.clampedAt(i, j);
            P = std::min({P, hc - plane.at(i, j), 0.5 * (hc + f.clampedAt(i, j - 1)) - plane.at(i, j - 0.5),
                          0.5 * (hc + f.clampedAt(i, j + 1)) - plane.at(i, j + 0.5)});
        }
    return P;
}

constexpr int kMaxBins = 40;

// One wedge of directions in one sense along x: slopes dy/dx in [mLo, mHi].
struct Wedge
{
    int dir;
    double mLo, mHi;
};

// A wedge's walk against one reference plane: the bins so far, and their largest A. (No
// initializers: a call sets up only the walks it uses, a few of the 2 x 64 x N it has room for.)
struct Walk
{
    double maxA;
    Bin bins[kMaxBins];
};

// x-major radius valid for every texel of the block [i0, i1] x [j0, j1] against each of N
// reference planes (each radius valid on its own): the rays start anywhere on those texels'
// centreline segments, so each bin's region spans the whole block. All wedges walk in lockstep,
// bin by bin, so a plane's first violation anywhere ends its work; the bins' regions are the
// same for every plane, bounded in one pass.
template <int N>
void radiusXMajor(const Heightfield& f, const MinMaxPyramid& pyr, const Plane (&plane)[N], int i0, int i1, int j0,
                  int j1, double eps, int maxRadius, int wedges, int (&radius)[N])
{
    double P[N];
    bool open[N];
    int stillOpen = N;
    for (int n = 0; n < N; ++n)
    {
        P[n] = lowestStart(f, plane[n], i0, i1, j0, j1);
        open[n] = true;
        radius[n] = maxRadius;
    }
    const int nWalks = 2 * wedges;
    Wedge wedge[2 * 64];
    Walk walks[N][2 * 64];
    for (int w = 0; w < nWalks; ++w)
    {
        const int k = w / 2;
        wedge[w] = Wedge{w % 2 == 0 ? 1 : -1, -1.0 + 2.0 * k / wedges, -1.0 + 2.0 * (k + 1) / wedges};
        for (int n = 0; n < N; ++n) walks[n][w].maxA = -std::numeric_limits<double>::infinity();
    }
    for (int sLo = 0, bin = 0; sLo < maxRadius && stillOpen > 0; ++bin)
    {
        const int sHi = std::min(sLo + binLength(sLo), maxRadius);
        for (int w = 0; w < nWalks && stillOpen > 0; ++w)
        {
            const Wedge& shape = wedge[w];
            const double x0 = shape.dir > 0 ? i0 + sLo : i0 - sHi, x1 = shape.dir > 0 ? i1 + sHi : i1 - sLo;
            const double y0 = j0 - 0.5 + std::min(shape.mLo * sLo, shape.mLo * sHi);
            const double y1 = j1 + 0.5 + std::max(shape.mHi * sLo, shape.mHi * sHi);
            double lo[N], hi[N];
            regionBound(f, pyr, plane, open, x0, x1, y0, y1, lo, hi);
            for (int n = 0; n < N; ++n)
            {
                if (!open[n]) continue;
                Walk& wk = walks[n][w];
                const double B = lo[n];
                wk.bins[bin] = Bin{hi[n] - eps, double(sLo), double(sHi)};
                wk.maxA = std::max(wk.maxA, wk.bins[bin].A);
                if (wk.maxA > std::min(P[n], B))
                    for (int a = 0; a <= bin; ++a)
                        if (violates(wk.bins[a], B, sLo, sHi, P[n], a == bin))
                        {
                            radius[n] = sLo;
                            open[n] = false;
                            --stillOpen;
                            break;
                        }
            }
        }
        sLo = sHi;
    }
}

int radiusXMajor(const Heightfield& f, const MinMaxPyramid& pyr, const Plane& plane, int i0, int i1, int j0, int j1, double eps,
                 int maxRadius, int wedges)
{
    const Plane planes[1] = {plane};
    int r[1];
    radiusXMajor(f, pyr, planes, i0, i1, j0, j1, eps, maxRadius, wedges, r);
    return r[0];
}

// x-major radii of every texel of f, into out (row-major, f's size). Blocks of up to 32 x 32
// texels first: where a block's radius at epsilon 0 is at least 4 times its side, its texels
// share the block's radius (a lower bound of each texel's own, close to it relative to its
// size); elsewhere the block splits, down to single texels.
void computeXMajor(const Heightfield& f, const SafetyRadiusParams& params, std::vector<int>& out,
                   const std::function<void(int)>& rowDone)
{
    const MinMaxPyramid pyr(f);
    out.assign(f.size(), 0);
    const int W = f.width(), H = f.height();
    constexpr int kTop = 32;
    // The block's radius at epsilon (flat and own-slope references; both valid, keep the larger).
    auto blockRadius = [&](int i0, int i1, int j0, int j1, int flatAtEpsilon) {
        const int jc = (j0 + j1) / 2, ic = (i0 + i1) / 2;
        const Plane slope{(f.clampedAt(i1 + 1, jc) - f.clampedAt(i0 - 1, jc)) / (i1 - i0 + 2.0),
                          (f.clampedAt(ic, j1 + 1) - f.clampedAt(ic, j0 - 1)) / (j1 - j0 + 2.0)};
        const bool sloped = slope.gx != 0.0 || slope.gy != 0.0;
        if (flatAtEpsilon < 0 && sloped)
        {
            // Both references in one walk (the same regions); the slope's counts only where the
            // flat one stops short of the largest radius, as it did when walked on its own.
            const Plane both[2] = {Plane(), slope};
            int r[2];
            radiusXMajor(f, pyr, both, i0, i1, j0, j1, params.epsilon, params.maxRadius, params.wedges, r);
            return r[0] < params.maxRadius ? std::max(r[0], r[1]) : r[0];
        }
        int r = flatAtEpsilon >= 0 ? flatAtEpsilon
                                   : radiusXMajor(f, pyr, Plane(), i0, i1, j0, j1, params.epsilon, params.maxRadius, params.wedges);
        if (r < params.maxRadius && sloped)
            r = std::max(r, radiusXMajor(f, pyr, slope, i0, i1, j0, j1, params.epsilon, params.maxRadius, params.wedges));
        return r;
    };
    // Whether a block keeps one radius is decided at epsilon = 0, so the decisions do not depend
    // on epsilon and every texel's radius stays non-decreasing in epsilon.
    std::function<void(int, int, int)> solve = [&](int i0, int j0, int size) {
        const int i1 = std::min(i0 + size, W) - 1, j1 = std::min(j0 + size, H) - 1;
        if (i0 > i1 || j0 > j1) return;
        int r = -1;
        if (size > 1)
        {
            const int r0 = radiusXMajor(f, pyr, Plane(), i0, i1, j0, j1, 0.0, params.maxRadius, params.wedges);
            if (r0 < 4 * size)
            {
                const int half = size / 2;
                solve(i0, j0, half);
                solve(i0 + half, j0, half);
                solve(i0, j0 + half, half);
                solve(i0 + half, j0 + half, half);
                return;
            }
            if (params.epsilon == 0.0) r = r0;
        }
        r = blockRadius(i0, i1, j0, j1, r);
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i) out[std::size_t(j) * W + i] = r;
    };
    const int blockRows = (H + kTop - 1) / kTop;
    detail::parallelFor(blockRows, params.threads, [&](int bj) {
        for (int i0 = 0; i0 < W; i0 += kTop) solve(i0, bj * kTop, kTop);
        for (int j = bj * kTop; j < std::min(H, (bj + 1) * kTop); ++j) rowDone(j);
    });
}

}

SafetyRadius SafetyRadius::compute(const Heightfield& field, const SafetyRadiusParams& params)
{
    if (!(params.epsilon >= 0.0 && params.epsilon <= 1.0))
    {
        std::ostringstream msg;
        msg << "osgRelief::SafetyRadius: epsilon " << params.epsilon << " is out of range [0, 1]";
        throw std::invalid_argument(msg.str());
    }
    if (params.maxRadius < 1 || params.maxRadius > 255)
    {
        std::ostringstream msg;
        msg << "osgRelief::SafetyRadius: maxRadius " << params.maxRadius << " is out of range [1, 255]";
        throw std::invalid_argument(msg.str());
    }
    if (params.wedges < 1 || params.wedges > 64)
    {
        std::ostringstream msg;
        msg << "osgRelief::SafetyRadius: wedges " << params.wedges << " is out of range [1, 64]";
        throw std::invalid_argument(msg.str());
    }

    const std::thread::id caller = std::this_thread::get_id();
    const int totalRows = field.height() + field.width();
    std::atomic<int> rowsDone{0};
    std::atomic<int> lastReported{-1};
    auto rowDone = [&](int) {
        const int done = ++rowsDone;
        if (!params.progress || std::this_thread::get_id() != caller) return;
        const int percent = int(100.0 * done / totalRows);
        if (percent != lastReported.exchange(percent)) params.progress(double(done) / totalRows);
    };

    std::vector<int> rx, ry;
    computeXMajor(field, params, rx, rowDone);
    // y-major rays are x-major rays of the transposed field.
    const Heightfield t = field.transposed();
    computeXMajor(t, params, ry, rowDone);

    SafetyRadius result(field.width(), field.height(), params.epsilon);
    for (int j = 0; j < field.height(); ++j)
        for (int i = 0; i < field.width(); ++i)
            result.set(i, j, std::min(rx[std::size_t(j) * field.width() + i], ry[std::size_t(i) * t.width() + j]));
    if (params.progress) params.progress(1.0);
    return result;
}

}
