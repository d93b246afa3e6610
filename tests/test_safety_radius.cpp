// The safety radius against its own definition (osgRelief/SafetyRadius), by brute force.
#include "BruteForce.h"
#include "StiffCases.h"

#include <osgRelief/Heightfield>
#include <osgRelief/Intersection>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/SafetyRadius>

#include "Parallel.h"
#include "ReferenceHeightfields.h"

#include <gtest/gtest.h>

#include <random>
#include <thread>
#include <vector>

using namespace osgRelief;

namespace {

struct Violation
{
    bool found = false;
    int i = 0, j = 0, r = 0;
    double dip = 0.0;
};

// Lines that start at or above the surface on a centreline of a texel with radius r and are
// checked for "more than eps below, then above again" over r texels of major-axis travel.
// Most lines are the extremal ones: through the surface at p and at a later point b, so they
// dip wherever the surface rises above that chord.
Violation check(const Heightfield& f, const SafetyRadius& radius, double eps, int lines, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::uniform_int_distribution<int> ti(0, f.width() - 1), tj(0, f.height() - 1);
    const double tol = 1e-7;
    Violation v;
    for (int n = 0; n < lines && !v.found; ++n)
    {
        const int i = ti(rng), j = tj(rng);
        const int r = radius.at(i, j);
        if (r == 0) continue;
        const bool xMajor = u(rng) < 0.5;
        const double sign = u(rng) < 0.5 ? 1.0 : -1.0;
        const double slope = 2.0 * u(rng) - 1.0;       // minor per major, |slope| <= 1
        const double offset = u(rng) - 0.5;            // where on the centreline segment
        const double reach = r * (n % 4 == 0 ? 1.0 : u(rng));
        // p and b in texel coordinates
        const double px = xMajor ? i : i + offset, py = xMajor ? j + offset : j;
        const double bx = xMajor ? px + sign * reach : px + slope * reach;
        const double by = xMajor ? py + slope * reach : py + sign * reach;
        const double hp = f.sample(px, py), hb = f.sample(bx, by);
        double wp, wb;
        if (n % 3 != 2) { wp = hp + (n % 7 == 0 ? 0.0 : 1e-3 * u(rng)); wb = hb + 1e-9; }
        else { wp = hp + 0.3 * u(rng); wb = wp + (2.0 * u(rng) - 1.0) * 1.5; }
        // Sample the line from p to its full radius: 64 samples per texel of major travel near
        // p, at most 2048 in all (constant fields have radius 255 everywhere).
        const int samples = std::min(2048, 64 * r);
        bool below = false;
        double deepest = 0.0;
        for (int k = 1; k <= samples && !v.found; ++k)
        {
            const double s = double(k) / samples * r / reach; // in units of the p->b segment
            const double x = px + (bx - px) * s, y = py + (by - py) * s;
            const double w = wp + (wb - wp) * s;
            const double g = w - f.sample(x, y);
            if (g < -eps - tol) { below = true; deepest = std::min(deepest, g); }
            else if (below && g > tol)
            {
                v.found = true;
                v.i = i; v.j = j; v.r = r; v.dip = deepest;
            }
        }
    }
    return v;
}

std::vector<stiff::Case> radiusFields()
{
    std::vector<stiff::Case> out;
    for (stiff::Case& c : stiff::cases(false))
        if (c.name != "size1x1" && c.name != "size1x1_full" && c.name != "size2x2_full") out.push_back(std::move(c));
    out.push_back({"terrain64", osgReliefScenes::terrain(64)});
    out.push_back({"grid64", osgReliefScenes::grid(64)});
    out.push_back({"needles64", osgReliefScenes::needles(64)});
    // Smooth fields: large radii where the surface is a bowl, small where it is a dome.
    {
        Heightfield bowl(48, 48);
        for (int j = 1; j < 47; ++j)
            for (int i = 1; i < 47; ++i)
            {
                const double x = (i - 23.5) / 23.5, y = (j - 23.5) / 23.5;
                bowl.at(i, j) = float(0.2 + 0.3 * (x * x + y * y));
            }
        out.push_back({"bowl", bowl});
    }
    return out;
}

}

TEST(SafetyRadius, HoldsItsDefinitionOnRandomAndStiffFields)
{
    for (double eps : {0.0, 0.05, 0.2})
        for (const stiff::Case& c : radiusFields())
        {
            SafetyRadiusParams p;
            p.epsilon = eps;
            const SafetyRadius radius = SafetyRadius::compute(c.field, p);
            const Violation v = check(c.field, radius, eps, 40000, 1234);
            ASSERT_FALSE(v.found) << c.name << " eps " << eps << ": texel (" << v.i << ", " << v.j << ") radius "
                                  << v.r << " admits a line that dips " << v.dip << " and comes back above";
        }
}

TEST(SafetyRadius, CheckerCatchesAnInflatedRadius)
{
    // The oracle must be able to fail: one more texel than computed, or a radius where the
    // computation found none, must be caught somewhere.
    for (const char* name : {"grid64", "needles64", "terrain64"})
    {
        const Heightfield f = osgReliefScenes::reference(std::string(name).substr(0, std::string(name).size() - 2), 64);
        const SafetyRadius exact = SafetyRadius::compute(f);
        SafetyRadius inflated(f.width(), f.height());
        for (int j = 0; j < f.height(); ++j)
            for (int i = 0; i < f.width(); ++i) inflated.set(i, j, std::min(255, 2 * exact.at(i, j) + 2));
        EXPECT_TRUE(check(f, inflated, 0.0, 200000, 99).found) << name;
    }
}

TEST(SafetyRadius, NeverShrinksAsEpsilonGrows)
{
    for (const stiff::Case& c : radiusFields())
    {
        std::vector<std::uint8_t> previous;
        for (double eps : {0.0, 0.01, 0.05, 0.2, 1.0})
        {
            SafetyRadiusParams p;
            p.epsilon = eps;
            const SafetyRadius r = SafetyRadius::compute(c.field, p);
            for (std::size_t k = 0; k < previous.size(); ++k)
            {
                ASSERT_GE(r.data()[k], previous[k]) << c.name << " eps " << eps << " texel " << k;
            }
            previous = r.data();
        }
    }
}

TEST(SafetyRadius, IsLargeOverFlatGroundAndZeroAtPeaks)
{
    // Flat regions must keep their radius (the walk's whole point); a peak's own texel cannot.
    const Heightfield f = osgReliefScenes::grid(128);
    const SafetyRadius r = SafetyRadius::compute(f);
    // Texel (8, 8) is in the middle of the first cell of the grid (walls at 16, 32, ...).
    EXPECT_GE(r.at(8, 8), 3);
    Heightfield needle(32, 32);
    needle.at(16, 16) = 1.0f;
    const SafetyRadius rn = SafetyRadius::compute(needle);
    EXPECT_EQ(rn.at(16, 16), 0);
    EXPECT_GE(rn.at(4, 4), 4);
    // epsilon = 1 admits any dip: the radius is the maximum everywhere.
    SafetyRadiusParams all;
    all.epsilon = 1.0;
    all.maxRadius = 40;
    const SafetyRadius r1 = SafetyRadius::compute(needle, all);
    for (std::uint8_t v : r1.data()) ASSERT_EQ(v, 40);
}

TEST(SafetyRadius, RejectsBadParameters)
{
    const Heightfield f(8, 8);
    SafetyRadiusParams p;
    p.epsilon = -0.1;
    EXPECT_THROW(SafetyRadius::compute(f, p), std::invalid_argument);
    p.epsilon = NAN;
    EXPECT_THROW(SafetyRadius::compute(f, p), std::invalid_argument);
    p = SafetyRadiusParams();
    p.maxRadius = 256;
    EXPECT_THROW(SafetyRadius::compute(f, p), std::invalid_argument);
    p = SafetyRadiusParams();
    p.wedges = 0;
    EXPECT_THROW(SafetyRadius::compute(f, p), std::invalid_argument);
}

TEST(SafetyRadius, SameResultOnAnyThreadCountAndReportsProgress)
{
    const Heightfield f = osgReliefScenes::terrain(96);
    SafetyRadiusParams p;
    p.epsilon = 0.02;
    p.threads = 1;
    const SafetyRadius one = SafetyRadius::compute(f, p);
    p.threads = 3;
    double last = -1.0;
    int calls = 0;
    p.progress = [&](double x) { EXPECT_GE(x, last); last = x; ++calls; };
    const SafetyRadius three = SafetyRadius::compute(f, p);
    EXPECT_EQ(one.data(), three.data());
    EXPECT_GT(calls, 2);
    EXPECT_DOUBLE_EQ(last, 1.0);
}

// Progress is reported from the calling thread, so the loop must give that thread work: with
// more workers than items the spawned ones could otherwise take every item (a CI machine saw
// only the final 1.0 reported for a 96^2 field on 3 threads).
TEST(SafetyRadius, TheCallingThreadAlwaysRunsTheFirstItem)
{
    const std::thread::id caller = std::this_thread::get_id();
    for (int round = 0; round < 50; ++round)
    {
        std::vector<std::thread::id> ran(3);
        osgRelief::detail::parallelFor(3, 8, [&](int i) { ran[std::size_t(i)] = std::this_thread::get_id(); });
        ASSERT_EQ(ran[0], caller) << "round " << round;
    }
    int calls = 0;
    osgRelief::detail::parallelFor(0, 4, [&](int) { ++calls; });
    EXPECT_EQ(calls, 0);
}

TEST(Robust, BothZeroRadiusPoliciesAndExactnessAtEpsilonZero)
{
    // Needles make zero radii; StepExact must then agree with analytic, ClampToOne may not.
    const Heightfield f = osgReliefScenes::needles(64);
    const SafetyRadius radius = SafetyRadius::compute(f);
    RobustParams exact, clamp;
    clamp.zeroRadius = ZeroRadius::ClampToOne;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int hits = 0, exactMisses = 0, clampDiffers = 0, exactFetches = 0, clampFetches = 0;
    for (int n = 0; n < 20000; ++n)
    {
        const glm::dvec3 target(u(rng), u(rng), 0.2 * u(rng));
        const double az = 2 * M_PI * u(rng), el = 0.05 + 0.5 * u(rng);
        const glm::dvec3 o = target + 2.0 * glm::dvec3(std::cos(az) * std::cos(el), std::sin(az) * std::cos(el), std::sin(el));
        const Ray r{o, target - o};
        const Hit a = intersectAnalytic(f, r);
        const Hit e = intersectRobust(f, radius, r, exact);
        const Hit c = intersectRobust(f, radius, r, clamp);
        exactFetches += e.fetches;
        clampFetches += c.fetches;
        if (!a.hit) continue;
        ++hits;
        if (!e.hit || bruteforce::texelDistance(f, r, a.t, e.t) > 0.05) ++exactMisses;
        if (c.hit != a.hit || (c.hit && bruteforce::texelDistance(f, r, a.t, c.t) > 0.05)) ++clampDiffers;
    }
    EXPECT_GT(hits, 500);
    EXPECT_EQ(exactMisses, 0);
    EXPECT_LT(clampFetches, exactFetches) << "clamping should save work";
    RecordProperty("clamp_differs", clampDiffers);
}
