#include <osgRelief/ReliefProjection>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <gtest/gtest.h>

#include <random>

using osgRelief::ReliefProjection;

namespace {

std::vector<ReliefProjection> projections()
{
    std::vector<ReliefProjection> p;
    p.push_back(ReliefProjection::box({-1, -2, -3}, {4, 5, 6}));
    p.push_back(ReliefProjection::box({1e6, -1e6, 1e6}, {1e6 + 12.5, -1e6 + 3.0, 1e6 + 40.0}));
    p.push_back(ReliefProjection::orthographic({1, 2, 3}, {2, 0, 0}, {0, 0, 3}, {0, -1.5, 0}));
    p.push_back(ReliefProjection::reverseFrustum({0, 0, 0}, {2, 0, 0}, {0, 3, 0}, {0, 0, 1}, 5.0, 2.0));
    p.push_back(ReliefProjection::reverseFrustum({1e6, 2e6, -1e6}, {0, 4, 0}, {0, 0, 4}, {1, 0, 0}, 20.0, 6.0));
    // Apex nearly touching the base.
    p.push_back(ReliefProjection::reverseFrustum({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, 1e-3, 1.0));
    return p;
}

double scaleOf(const glm::dvec3& v) { return std::max(1.0, glm::length(v)); }

}

TEST(ReliefProjection, BoxMapsOntoTheUnitCube)
{
    const ReliefProjection p = ReliefProjection::box({-1, -2, -3}, {4, 5, 6});
    EXPECT_EQ(p.kind(), ReliefProjection::Kind::Orthographic);
    const glm::dvec3 a = p.toNormalized({-1, -2, -3}), b = p.toNormalized({4, 5, 6});
    EXPECT_NEAR(glm::length(a), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(b - glm::dvec3(1.0)), 0.0, 1e-12);
    EXPECT_NEAR(p.toNormalized({1.5, 1.5, -3}).z, 0.0, 1e-12);
}

TEST(ReliefProjection, FrustumBaseAndFarFace)
{
    const ReliefProjection p = ReliefProjection::reverseFrustum({0, 0, 0}, {2, 0, 0}, {0, 4, 0}, {0, 0, 1}, 3.0, 1.5);
    EXPECT_EQ(p.kind(), ReliefProjection::Kind::Perspective);
    // Base corners at w = 0.
    EXPECT_NEAR(glm::length(p.toNormalized({-1, -2, 0}) - glm::dvec3(0, 0, 0)), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(p.toNormalized({1, 2, 0}) - glm::dvec3(1, 1, 0)), 0.0, 1e-12);
    // The far face is larger by (3 + 1.5) / 3: reverse perspective.
    const double k = 4.5 / 3.0;
    EXPECT_NEAR(glm::length(p.toNormalized({k, 2 * k, 1.5}) - glm::dvec3(1, 1, 1)), 0.0, 1e-12);
    // Projection lines meet at the apex behind the base: points on one line share (u, v).
    const glm::dvec3 apex(0, 0, -3), base(0.5, -1.0, 0.0);
    const glm::dvec3 q1 = p.toNormalized(apex + 1.2 * (base - apex)), q2 = p.toNormalized(apex + 1.4 * (base - apex));
    EXPECT_NEAR(q1.x, q2.x, 1e-12);
    EXPECT_NEAR(q1.y, q2.y, 1e-12);
    EXPECT_LT(q1.z, q2.z);
}

TEST(ReliefProjection, RoundTripIsExactToOneInAMillion)
{
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.2, 1.2);
    for (const ReliefProjection& p : projections())
        for (int n = 0; n < 2000; ++n)
        {
            const glm::dvec3 uvw(u(rng), u(rng), std::clamp(u(rng), 0.0, 1.0));
            const glm::dvec3 world = p.toWorld(uvw);
            const glm::dvec3 back = p.toNormalized(world);
            ASSERT_LT(glm::length(back - uvw), 1e-6 * scaleOf(uvw));
            const glm::dvec3 again = p.toWorld(back);
            ASSERT_LT(glm::length(again - world), 1e-6 * glm::length(world) + 1e-9);
        }
}

TEST(ReliefProjection, WorldLinesStayLinesAndRaysKeepTheirSense)
{
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(0.0, 1.0), s(-1.0, 1.0);
    for (const ReliefProjection& p : projections())
        for (int n = 0; n < 500; ++n)
        {
            // A world segment between two points inside the view volume.
            const glm::dvec3 a = p.toWorld({u(rng), u(rng), u(rng)}), b = p.toWorld({u(rng), u(rng), u(rng)});
            const glm::dvec3 dir = b - a;
            osgRelief::Ray ray;
            ASSERT_TRUE(p.toNormalizedRay(a, dir, ray));
            const glm::dvec3 na = p.toNormalized(a);
            ASSERT_LT(glm::length(ray.origin - na), 1e-9 * scaleOf(na));
            for (double f : {0.25, 0.5, 0.75, 1.0})
            {
                const glm::dvec3 q = p.toNormalized(a + f * dir);
                // On the normalized line, ahead of the origin.
                const glm::dvec3 rel = q - ray.origin;
                const double along = glm::dot(rel, ray.direction) / glm::dot(ray.direction, ray.direction);
                EXPECT_GT(along, 0.0);
                const glm::dvec3 off = rel - along * ray.direction;
                ASSERT_LT(glm::length(off), 1e-7 * scaleOf(rel)) << "point " << f << " leaves the line";
                // And back to the world parameter.
                ASSERT_NEAR(p.worldParameter(q, a, dir), f, 1e-6);
            }
        }
}

TEST(ReliefProjection, DepthOfAHit)
{
    const glm::dmat4 proj = glm::perspective(glm::radians(45.0), 4.0 / 3.0, 1.0, 100.0);
    const glm::dmat4 view = glm::lookAt(glm::dvec3(0, 0, 10), glm::dvec3(0), glm::dvec3(0, 1, 0));
    const glm::dmat4 vp = proj * view;
    EXPECT_NEAR(ReliefProjection::windowDepth({0, 0, 9}, vp), 0.0, 1e-12);
    EXPECT_NEAR(ReliefProjection::windowDepth({0, 0, -90}, vp), 1.0, 1e-12);
    const double d1 = ReliefProjection::windowDepth({0, 0, 0}, vp), d2 = ReliefProjection::windowDepth({0, 0, -1}, vp);
    EXPECT_LT(d1, d2);
}

TEST(ReliefProjection, DegenerateVolumesAreRejectedWithTheValue)
{
    try
    {
        ReliefProjection::box({0, 0, 0}, {1, 1, 0});
        FAIL() << "zero-thickness box accepted";
    }
    catch (const std::invalid_argument& e)
    {
        EXPECT_NE(std::string(e.what()).find("(1, 1, 0)"), std::string::npos) << e.what();
    }
    EXPECT_THROW(ReliefProjection::orthographic({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 0, 1}), std::invalid_argument);
    EXPECT_THROW(ReliefProjection::reverseFrustum({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0.0, 1.0), std::invalid_argument);
    EXPECT_THROW(ReliefProjection::reverseFrustum({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 1}, 1.0, 1.0), std::invalid_argument);
    EXPECT_THROW(ReliefProjection::box({0, 0, NAN}, {1, 1, 1}), std::invalid_argument);
    // An eye on the apex plane has no finite image.
    const ReliefProjection f = ReliefProjection::reverseFrustum({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, 2.0, 1.0);
    osgRelief::Ray r;
    EXPECT_FALSE(f.toNormalizedRay({0.3, 0.1, -2.0}, {0, 0, 1}, r));
    EXPECT_TRUE(f.toNormalizedRay({0.3, 0.1, -1.0}, {0, 0, 1}, r));
}
