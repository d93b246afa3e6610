// CPU intersection methods against brute force, on random fields and the stiff suite.
#include "BruteForce.h"
#include "StiffCases.h"

#include <osgRelief/Heightfield>
#include <osgRelief/Intersection>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/ReliefImposter>
#include <osgRelief/SafetyRadius>
#include <osgRelief/ShaderSource>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace osgRelief;

namespace {

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Rays from a sphere around the box toward random points inside it, plus eyes inside the box.
std::vector<Ray> randomRays(int count, unsigned seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0), s(-1.0, 1.0);
    std::vector<Ray> rays;
    for (int n = 0; n < count; ++n)
    {
        Ray r;
        const glm::dvec3 target(u(rng), u(rng), u(rng));
        if (n % 5 == 4)
        {
            r.origin = glm::dvec3(u(rng), u(rng), u(rng));
            r.direction = glm::dvec3(s(rng), s(rng), s(rng));
        }
        else
        {
            glm::dvec3 d(s(rng), s(rng), s(rng) * 0.5 + 0.5);
            if (glm::length(d) < 1e-3) d = glm::dvec3(0, 0, 1);
            r.origin = glm::dvec3(0.5) + 2.0 * glm::normalize(d);
            r.direction = target - r.origin;
        }
        rays.push_back(r);
    }
    return rays;
}

// The stiff rays of doc/design.md, Measurement that are about direction, not the field.
std::vector<Ray> stiffRays()
{
    std::vector<Ray> rays;
    for (double a : {0.13, 0.5, 0.77})
    {
        rays.push_back({{a, -0.5, 0.6}, {0.0, 1.0, -0.2}}); // dx = +0
        rays.push_back({{a, 1.5, 0.6}, {-0.0, -1.0, -0.3}}); // dx = -0
        rays.push_back({{-0.5, a, 0.5}, {1.0, 0.0, -0.1}}); // dy = +0
        rays.push_back({{1.5, a, 0.5}, {-1.0, -0.0, -0.1}}); // dy = -0
        rays.push_back({{a, 1.0 - a, 2.0}, {0.0, 0.0, -1.0}}); // vertical
        rays.push_back({{a, 1.0 - a, 2.0}, {-0.0, -0.0, -1.0}});
        rays.push_back({{a, 1.0 - a, -1.0}, {0.0, 0.0, 1.0}}); // vertical, from below
        const double g = std::tan(0.1 * M_PI / 180.0); // 0.1 degree over the base
        rays.push_back({{-0.5, a, 0.01 + 1.7 * g}, {1.0, 0.3, -g}});
        rays.push_back({{1.5, a, 0.3}, {-1.0, 0.2, -0.5 * g}});
        rays.push_back({{a, a, 0.5}, {0.7, -0.2, 0.0}}); // horizontal, eye inside
        rays.push_back({{a, 0.5, 0.9}, {0.3, 0.4, -0.5}}); // eye inside, downward
        rays.push_back({{a, 0.5, 0.2}, {0.0, 0.0, 0.0}}); // zero direction
    }
    rays.push_back({{0.5, 0.5, 3.0}, {0.0, 0.0, 0.0}});
    return rays;
}

struct Methods
{
    const Heightfield& f;
    MinMaxPyramid pyramid;
    SafetyRadius radius;
    explicit Methods(const Heightfield& field) : f(field), pyramid(field), radius(SafetyRadius::compute(field)) {}
};

void expectSane(const Hit& h, const std::string& what)
{
    EXPECT_FALSE(h.exhausted) << what;
    if (h.hit)
    {
        EXPECT_TRUE(finite(h.uvw)) << what;
        EXPECT_TRUE(std::isfinite(h.t)) << what;
        EXPECT_GE(h.uvw.z, -1e-9) << what;
        EXPECT_LE(h.uvw.z, 1.0 + 1e-9) << what;
    }
}

}

TEST(Analytic, MatchesDenseBruteForceOnRandomFields)
{
    int compared = 0, grazes = 0;
    for (unsigned seed = 1; seed <= 4; ++seed)
    {
        const Heightfield f = stiff::random(12 + seed, 16 - seed, seed);
        for (const Ray& r : randomRays(1000, 100 + seed))
        {
            const Hit a = intersectAnalytic(f, r);
            const double tb = bruteforce::firstHit(f, r, 512);
            if (a.hit && tb < bruteforce::kInf)
            {
                ++compared;
                ASSERT_LT(bruteforce::texelDistance(f, r, a.t, tb), 1e-4) << "seed " << seed;
            }
            else if (a.hit != (tb < bruteforce::kInf))
            {
                // Only a graze narrower than the march's step may differ: the ray barely dips.
                const double t = a.hit ? a.t : tb;
                ASSERT_GT(bruteforce::deepestDip(f, r, t), -1e-6) << "seed " << seed;
                ++grazes;
            }
        }
    }
    EXPECT_GT(compared, 2000);
    EXPECT_LT(grazes, 10);
}

TEST(Methods, StiffSuiteTerminatesAndExactMethodsMissNothing)
{
    std::vector<Ray> rays = stiffRays();
    const std::vector<Ray> random = randomRays(400, 42);
    rays.insert(rays.end(), random.begin(), random.end());
    for (const stiff::Case& c : stiff::cases(false))
    {
        Methods m(c.field);
        for (std::size_t k = 0; k < rays.size(); ++k)
        {
            const Ray& r = rays[k];
            const std::string what = c.name + " ray " + std::to_string(k);
            const Hit b = intersectBinary(c.field, r);
            const Hit e = intersectExact(c.field, r);
            const Hit a = intersectAnalytic(c.field, r);
            const Hit x = intersectMaxMip(c.field, m.pyramid, r);
            const Hit rs = intersectRobust(c.field, m.radius, r);
            RobustParams clamp;
            clamp.zeroRadius = ZeroRadius::ClampToOne;
            const Hit rc = intersectRobust(c.field, m.radius, r, clamp);
            for (const Hit* h : {&b, &e, &a, &x, &rs, &rc}) expectSane(*h, what);

            const double tb = bruteforce::firstHit(c.field, r, 256);
            if (tb < bruteforce::kInf)
            {
                for (const Hit* h : {&a, &x, &rs})
                {
                    ASSERT_TRUE(h->hit) << what << ": brute force hits at t=" << tb;
                    ASSERT_LT(bruteforce::texelDistance(c.field, r, h->t, tb), 2e-2) << what;
                }
            }
            // maxmip and analytic evaluate the same roots.
            ASSERT_EQ(a.hit, x.hit) << what;
            if (a.hit)
            {
                ASSERT_NEAR(a.t, x.t, 1e-9 * (1.0 + std::fabs(a.t))) << what;
            }
        }
    }
}

TEST(Methods, HugeFieldTerminates)
{
    const Heightfield f = stiff::random(4096, 4096, 5);
    const MinMaxPyramid pyramid(f);
    std::vector<Ray> rays = stiffRays();
    const std::vector<Ray> random = randomRays(40, 9);
    rays.insert(rays.end(), random.begin(), random.end());
    for (std::size_t k = 0; k < rays.size(); ++k)
    {
        const Ray& r = rays[k];
        const Hit a = intersectAnalytic(f, r);
        const Hit x = intersectMaxMip(f, pyramid, r);
        expectSane(a, "analytic " + std::to_string(k));
        expectSane(x, "maxmip " + std::to_string(k));
        expectSane(intersectExact(f, r), "exact " + std::to_string(k));
        expectSane(intersectBinary(f, r), "binary " + std::to_string(k));
        ASSERT_EQ(a.hit, x.hit) << k;
        const double tb = bruteforce::firstHit(f, r, 16);
        if (tb < bruteforce::kInf)
        {
            ASSERT_TRUE(a.hit) << k;
        }
    }
}

TEST(Exact, MissesTheSaddleThatAnalyticFinds)
{
    // A horizontal ray at w = 0.3 across the saddle cell between texels (2,2)..(3,3): on the two
    // centrelines it crosses the surface is at 0.1, in between it rises to about 0.5 (paper Fig. 3).
    const Heightfield f = stiff::saddle();
    const double W = f.width();
    auto toUV = [&](double x, double y) { return glm::dvec3((x + 0.5) / W, (y + 0.5) / W, 0.3); };
    Ray r;
    r.origin = toUV(3.9, 1.2);
    r.direction = toUV(2.1, 3.0) - toUV(3.0, 2.1);
    ASSERT_NEAR(f.sample(3.0, 2.1), 0.1, 1e-6);
    ASSERT_NEAR(f.sample(2.1, 3.0), 0.1, 1e-6);
    const Hit e = intersectExact(f, r);
    const Hit a = intersectAnalytic(f, r);
    EXPECT_FALSE(e.hit);
    ASSERT_TRUE(a.hit);
    EXPECT_NEAR(a.uvw.z, 0.3, 1e-12);
    const glm::dvec3 p = a.uvw;
    EXPECT_NEAR(f.sampleUV(p.x, p.y), 0.3, 1e-9);
    const double tb = bruteforce::firstHit(f, r, 4096);
    ASSERT_LT(tb, bruteforce::kInf);
    EXPECT_LT(bruteforce::texelDistance(f, r, a.t, tb), 1e-4);
}

TEST(Methods, CountFetchesAndRespectBounds)
{
    const Heightfield f = stiff::random(64, 64, 8);
    const MinMaxPyramid pyramid(f);
    const Ray r{{-0.2, 0.1, 1.2}, {1.0, 0.7, -0.9}};
    BinaryParams bp;
    const Hit b = intersectBinary(f, r, bp);
    EXPECT_LE(b.fetches, bp.linearSteps + bp.binarySteps);
    EXPECT_GT(b.fetches, bp.binarySteps);
    const Hit a = intersectAnalytic(f, r);
    EXPECT_EQ(a.fetches, a.iterations);
    EXPECT_LE(a.iterations, iterationBound(f));
    const Hit x = intersectMaxMip(f, pyramid, r);
    EXPECT_GT(x.fetches, 0);
}

TEST(Methods, NamesRoundTrip)
{
    for (Method m : {Method::Binary, Method::Exact, Method::Robust, Method::Analytic, Method::MaxMip})
    {
        Method parsed;
        ASSERT_TRUE(parseMethod(methodName(m), parsed));
        EXPECT_EQ(parsed, m);
    }
    Method parsed;
    EXPECT_FALSE(parseMethod("Binary", parsed));
}

TEST(ClipToUnitBox, HandlesSignedZeroAndOutsideRays)
{
    double t0, t1;
    EXPECT_TRUE(clipToUnitBox({{0.5, -1.0, 0.5}, {0.0, 1.0, 0.0}}, t0, t1));
    EXPECT_DOUBLE_EQ(t0, 1.0);
    EXPECT_DOUBLE_EQ(t1, 2.0);
    EXPECT_TRUE(clipToUnitBox({{0.5, -1.0, 0.5}, {-0.0, 1.0, -0.0}}, t0, t1));
    EXPECT_DOUBLE_EQ(t0, 1.0);
    EXPECT_FALSE(clipToUnitBox({{1.5, -1.0, 0.5}, {0.0, 1.0, 0.0}}, t0, t1));
    EXPECT_FALSE(clipToUnitBox({{0.5, 0.5, 2.0}, {0.0, 0.0, 1.0}}, t0, t1));
    EXPECT_FALSE(clipToUnitBox({{NAN, 0.5, 0.5}, {0.0, 0.0, 1.0}}, t0, t1));
    EXPECT_FALSE(clipToUnitBox({{0.5, 0.5, 0.5}, {0.0, 0.0, 0.0}}, t0, t1));
    EXPECT_TRUE(clipToUnitBox({{0.5, 0.5, 0.5}, {0.0, -0.0, 1.0}}, t0, t1));
    EXPECT_DOUBLE_EQ(t0, 0.0);
    EXPECT_DOUBLE_EQ(t1, 0.5);
}

// Every shader the library and the example city draw with lives in shaders/ and is embedded:
// the baker's and the city's too (no GLSL left inline in C++).
TEST(ShaderSource, EveryShaderIsEmbeddedWithItsVersionFirst)
{
    for (const char* name : {"relief.vert", "relief.frag", "bake.vert", "bake.frag", "bake_thin.geom", "city_mesh.vert", "city_mesh.frag"})
    {
        const std::string src = osgRelief::shaderSource(name);
        EXPECT_EQ(src.rfind("#version ", 0), 0u) << name;
        EXPECT_NE(src.find("void main()"), std::string::npos) << name;
    }
    EXPECT_TRUE(osgRelief::shaderSource("no-such.frag").empty());
}

// What C++ and GLSL share is written once (src/osgRelief/ShaderConstants.h) and reaches the
// shader as defines after its #version line.
TEST(ShaderConstants, TheShaderGetsTheLibrarysValues)
{
    const std::string frag = osgRelief::shaderSource("relief.frag");
    ASSERT_EQ(frag.rfind("#version 330 compatibility\n", 0), 0u) << "the #version line stays first";
    for (osgRelief::Method m : {osgRelief::Method::Binary, osgRelief::Method::Exact, osgRelief::Method::Robust, osgRelief::Method::Analytic,
                                osgRelief::Method::MaxMip})
    {
        std::string upper = osgRelief::methodName(m);
        for (char& c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
        EXPECT_NE(frag.find("#define OSGRELIEF_METHOD_" + upper + " " + std::to_string(int(m)) + "\n"), std::string::npos) << upper;
    }
    osg::ref_ptr<osgRelief::ReliefImposter> imposter = new osgRelief::ReliefImposter;
    EXPECT_NE(frag.find("#define OSGRELIEF_DEFAULT_METHOD " + std::to_string(int(imposter->getMethod())) + "\n"), std::string::npos)
        << "the shader's default method is the imposter's";
    const osgRelief::Heightfield f(8, 8);
    const int slack = osgRelief::iterationBound(f) - 2 * (8 + 8);
    EXPECT_NE(frag.find("#define OSGRELIEF_ITERATION_SLACK " + std::to_string(slack) + "\n"), std::string::npos);
    EXPECT_NE(frag.find("#define OSGRELIEF_GROUND 0.0001"), std::string::npos);
    const osgRelief::RobustParams rp;
    EXPECT_NE(frag.find("#define OSGRELIEF_ROBUST_BINARY_STEPS " + std::to_string(rp.maxBinarySteps) + "\n"), std::string::npos);
    EXPECT_NE(frag.find("#define OSGRELIEF_ROBUST_TOLERANCE 0.015625\n"), std::string::npos);
    // And no literal is left where a shared value belongs.
    EXPECT_EQ(frag.find("1.0 / 64.0"), std::string::npos);
    EXPECT_EQ(frag.find("GROUND = 1e-4"), std::string::npos);
}
