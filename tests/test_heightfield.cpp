#include <osgRelief/Heightfield>
#include <osgRelief/MinMaxPyramid>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using osgRelief::Heightfield;

TEST(Heightfield, AnySizeFromOneUp)
{
    EXPECT_THROW(Heightfield(0, 4), std::invalid_argument);
    EXPECT_THROW(Heightfield(4, -1), std::invalid_argument);
    const Heightfield one(1, 1, 0.25f);
    EXPECT_DOUBLE_EQ(one.sample(0.0, 0.0), 0.25);
    EXPECT_DOUBLE_EQ(one.sample(-3.0, 7.0), 0.25);
    EXPECT_DOUBLE_EQ(one.sampleUV(0.9, 0.1), 0.25);
    const Heightfield npot(37, 23);
    EXPECT_EQ(npot.size(), 37u * 23u);
}

TEST(Heightfield, BilinearAtTexelCentres)
{
    Heightfield f(3, 2);
    f.at(0, 0) = 0.0f; f.at(1, 0) = 1.0f; f.at(2, 0) = 0.5f;
    f.at(0, 1) = 0.2f; f.at(1, 1) = 0.4f; f.at(2, 1) = 0.9f;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(f.sample(i, j), f.at(i, j));
    EXPECT_NEAR(f.sample(0.5, 0.0), 0.5, 1e-12);
    EXPECT_NEAR(f.sample(0.5, 0.5), (0.0 + 1.0 + 0.2 + 0.4) / 4.0, 1e-7);
    // Texel centre (i, j) is at u = (i + 0.5) / W.
    EXPECT_NEAR(f.sampleUV(1.5 / 3.0, 0.5 / 2.0), 1.0, 1e-12);
    // Clamped outside the centre grid.
    EXPECT_DOUBLE_EQ(f.sample(-0.5, 0.0), 0.0);
    EXPECT_DOUBLE_EQ(f.sample(2.5, 1.0), f.at(2, 1));
    EXPECT_DOUBLE_EQ(f.sample(1e300, -1e300), f.at(2, 0));
    EXPECT_TRUE(std::isfinite(f.sample(NAN, 0.0)) || std::isnan(f.sample(NAN, 0.0)));
}

TEST(Heightfield, ZeroBorderValidationTranspose)
{
    Heightfield f(5, 4, 0.5f);
    EXPECT_FALSE(f.hasZeroBorder());
    f.clearBorder();
    EXPECT_TRUE(f.hasZeroBorder());
    EXPECT_EQ(f.at(2, 2), 0.5f);
    EXPECT_EQ(f.validate(), "");
    f.at(3, 2) = NAN;
    EXPECT_NE(f.validate().find("(3, 2)"), std::string::npos);
    f.at(3, 2) = 1.5f;
    EXPECT_NE(f.validate().find("1.5"), std::string::npos);
    f.at(3, 2) = 0.7f;
    const Heightfield t = f.transposed();
    EXPECT_EQ(t.width(), 4);
    EXPECT_EQ(t.height(), 5);
    EXPECT_EQ(t.at(2, 3), 0.7f);
}

TEST(MinMaxPyramid, BoundsHoldOverRandomRectangles)
{
    Heightfield f(29, 17);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float& v : f.data()) v = u(rng);
    const osgRelief::MinMaxPyramid p(f);
    EXPECT_EQ(p.nodesX(0), 30);
    EXPECT_EQ(p.nodesY(p.levels() - 1), 1);
    std::uniform_real_distribution<double> x(-3.0, 32.0), y(-3.0, 20.0), e(0.0, 9.0);
    for (int n = 0; n < 3000; ++n)
    {
        const double x0 = x(rng), y0 = y(rng), x1 = x0 + e(rng), y1 = y0 + e(rng);
        float lo, hi;
        p.bound(x0, x1, y0, y1, lo, hi);
        for (int k = 0; k < 50; ++k)
        {
            const double sx = x0 + (x1 - x0) * k / 49.0, sy = y0 + (y1 - y0) * ((k * 7) % 50) / 49.0;
            const double h = f.sample(sx, sy);
            ASSERT_LE(lo, h + 1e-7);
            ASSERT_GE(hi, h - 1e-7);
        }
    }
}
