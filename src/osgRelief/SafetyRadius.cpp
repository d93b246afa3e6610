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

// Radius for rays whose major axis is x (both senses), at texel (i, j).
int radiusXMajor(const Heightfield& f, const MinMaxPyramid& pyr, int i, int j,
                 double eps, int maxRadius, int wedges, std::vector<Bin>& bins)
{
    // Lowest surface point on the texel's centreline segment x = i, |y - j| <= 1/2.
    const double hc = f.clampedAt(i, j);
    const double P = std::min({hc, 0.5 * (hc + f.clampedAt(i, j - 1)), 0.5 * (hc + f.clampedAt(i, j + 1))});

    int best = maxRadius;
    for (int dir = 1; dir >= -1; dir -= 2)
        for (int k = 0; k < wedges; ++k)
        {
            const double mLo = -1.0 + 2.0 * k / wedges, mHi = -1.0 + 2.0 * (k + 1) / wedges;
            bins.clear();
            double maxA = -std::numeric_limits<double>::infinity();
            for (int sLo = 0; sLo < best;)
            {
                const int sHi = std::min(sLo + binLength(sLo), maxRadius);
                const double x0 = dir > 0 ? i + sLo : i - sHi, x1 = dir > 0 ? i + sHi : i - sLo;
                const double y0 = j - 0.5 + std::min(mLo * sLo, mLo * sHi);
                const double y1 = j + 0.5 + std::max(mHi * sLo, mHi * sHi);
                float lo, hi;
                pyr.bound(x0, x1, y0, y1, lo, hi);
                const double B = lo;
                bins.push_back(Bin{hi - eps, double(sLo), double(sHi)});
                maxA = std::max(maxA, bins.back().A);
                bool bad = false;
                if (maxA > std::min(P, B))
                    for (std::size_t a = 0; a < bins.size() && !bad; ++a)
                        bad = violates(bins[a], B, sLo, sHi, P, a + 1 == bins.size());
                if (bad) { best = sLo; break; }
                sLo = sHi;
            }
            if (best == 0) return 0;
        }
    return best;
}

// x-major radii of every texel of f, into out (row-major, f's size).
void computeXMajor(const Heightfield& f, const SafetyRadiusParams& params, std::vector<int>& out,
                   const std::function<void(int)>& rowDone)
{
    const MinMaxPyramid pyr(f);
    out.assign(f.size(), 0);
    detail::parallelFor(f.height(), params.threads, [&](int j) {
        std::vector<Bin> bins;
        bins.reserve(64);
        for (int i = 0; i < f.width(); ++i)
            out[std::size_t(j) * f.width() + i] =
                radiusXMajor(f, pyr, i, j, params.epsilon, params.maxRadius, params.wedges, bins);
        rowDone(j);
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
