// Internal to libosgRelief: the fixed-point encodings the .relief file stores and the imposter
// uploads (doc/design.md, "The asset"), one definition for both, so that an asset drawn as it
// was baked and as it was read back gives the same texels.
#ifndef OSGRELIEF_QUANTIZE_H
#define OSGRELIEF_QUANTIZE_H

#include <osgRelief/ReliefProjection>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace osgRelief {
namespace detail {

/** A depth in [0, 1] as 16-bit unsigned normalized: rounded up (`up`, so that a conservative
  * surface stays above what it holds; by a hundredth of a step less, so that a decoded value
  * encodes back to itself) or to nearest. */
inline std::uint16_t depthUnorm16(float h, bool up)
{
    const double c = std::clamp(double(h), 0.0, 1.0);
    const double q = up ? std::ceil(c * 65535.0 - 0.01) : std::round(c * 65535.0);
    return std::uint16_t(std::clamp(q, 0.0, 65535.0));
}

/** The hull's carve of one height texel (ReliefView::carve): how far below the texel's height
  * `h` (as drawn: 16-bit, rounded up) the nearest sample in its square (one sample wider) lies, in whole steps of
  * `step` (one texel of lateral size in the view's w), rounded down so that the carve stays above
  * what the texel holds; at most 254 steps; 255 where the square holds nothing. */
inline std::uint8_t carveCode(float h, float own, double step)
{
    if (!(own > 0.0f)) return 255;
    const double drop = (double(h) - double(own)) / step * (1.0 - 1e-4);
    return std::uint8_t(std::clamp(std::floor(drop), 0.0, 254.0));
}

/** One texel of an n x n view's lateral size in its normalized w: the carve's step (relief.frag
  * computes the same from the view's matrices, as half of twoTexelsDeep). */
inline double carveStep(const ReliefProjection& p, int n)
{
    return glm::length(p.toWorld({1.0 / n, 0.0, 0.0}) - p.toWorld({0.0, 0.0, 0.0})) /
        std::max(glm::length(p.toWorld({0.0, 0.0, 1.0}) - p.toWorld({0.0, 0.0, 0.0})), 1e-300);
}

/** The depth a carve code stands for, below the drawn height h16 (relief.frag's carveAt). */
inline float carveDepth(std::uint8_t code, std::uint16_t h16, double step)
{
    if (code == 255) return 0.0f;
    return float(std::max(0.0, double(h16) / 65535.0 - double(code) * step));
}

/** The hull's cover (ReliefView::cover) of a w x h view: whether sub-square (gx, gy) is covered,
  * counted 4 per height texel each way (bit 4 b + a of texel (gx / 4, gy / 4) for a = gx mod 4,
  * b = gy mod 4; relief.frag's coveredCell). Clamped to the edge texels, as the shader fetches. */
inline bool coveredSub(const std::uint16_t* cover, int w, int h, long gx, long gy)
{
    gx = std::clamp(gx, 0L, 4L * w - 1);
    gy = std::clamp(gy, 0L, 4L * h - 1);
    return (cover[std::size_t(gy / 4) * std::size_t(w) + std::size_t(gx / 4)] >> (4 * (gy % 4) + gx % 4)) & 1u;
}

/** Whether normalized (u, v) lies in a covered sub-square, or (margin m) within m sub-squares of
  * one: the cover is exact to half a bake sample (the baker's samples are 1 to 4 per texel, so one
  * sub-square or less). */
inline bool coveredAt(const std::uint16_t* cover, int w, int h, double u, double v, int margin = 0)
{
    const long gx = long(std::floor(std::clamp(u, -1.0, 2.0) * 4.0 * w)), gy = long(std::floor(std::clamp(v, -1.0, 2.0) * 4.0 * h));
    for (long dy = -margin; dy <= margin; ++dy)
        for (long dx = -margin; dx <= margin; ++dx)
            if (coveredSub(cover, w, h, gx + dx, gy + dy)) return true;
    return false;
}

/** A normal component as 8-bit signed normalized (OpenGL's decode: max(c / 127, -1)). */
inline std::int8_t normalSnorm8(float n) { return std::int8_t(std::lround(std::clamp(n, -1.0f, 1.0f) * 127.0f)); }

/** The octahedral code that stands for the zero vector where the asset says so
  * (ReliefAsset::zeroNormalCode): one of the four codes of -z, which octahedral8 never gives. */
constexpr std::uint8_t kZeroNormalCode[2] = {0, 255};

/** A direction as two octahedral components (Meyer et al., "On floating-point normal vectors",
  * 2010), each 8-bit unsigned normalized: the direction over its L1 norm, the lower half folded
  * over the diagonals. A zero vector gives +z. relief.frag's octahedralDecode is the inverse (to
  * about a degree). */
inline void octahedral8(const glm::vec3& n, std::uint8_t out[2])
{
    const float l1 = std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z);
    float x = l1 > 0.0f ? n.x / l1 : 0.0f, y = l1 > 0.0f ? n.y / l1 : 0.0f;
    if (l1 > 0.0f && n.z < 0.0f)
    {
        const float fx = (1.0f - std::fabs(y)) * (x >= 0.0f ? 1.0f : -1.0f), fy = (1.0f - std::fabs(x)) * (y >= 0.0f ? 1.0f : -1.0f);
        x = fx;
        y = fy;
    }
    out[0] = std::uint8_t(std::lround(std::clamp(x * 0.5f + 0.5f, 0.0f, 1.0f) * 255.0f));
    out[1] = std::uint8_t(std::lround(std::clamp(y * 0.5f + 0.5f, 0.0f, 1.0f) * 255.0f));
    // (0, 255) is kept for the zero vector (octahedralOrZero8); it stands for -z, as (255, 255) does.
    if (out[0] == kZeroNormalCode[0] && out[1] == kZeroNormalCode[1]) out[0] = 255;
}

/** A vertex normal as octahedral8 codes, or kZeroNormalCode where it is the zero vector (a
  * reader's smoothing of faces modelled on both sides, whose normals cancel at their shared
  * vertices: fixed function lights that vertex with its emission and ambient terms only). */
inline void octahedralOrZero8(const glm::vec3& n, std::uint8_t out[2])
{
    if (n == glm::vec3(0.0f))
    {
        out[0] = kZeroNormalCode[0];
        out[1] = kZeroNormalCode[1];
    }
    else octahedral8(n, out);
}

/** The unit direction two octahedral components stand for (as relief.frag decodes them). */
inline glm::vec3 octahedralDecode(std::uint8_t a, std::uint8_t b)
{
    const float x = float(a) / 255.0f * 2.0f - 1.0f, y = float(b) / 255.0f * 2.0f - 1.0f;
    glm::vec3 n(x, y, 1.0f - std::fabs(x) - std::fabs(y));
    if (n.z < 0.0f)
    {
        const float fx = (1.0f - std::fabs(y)) * (x >= 0.0f ? 1.0f : -1.0f), fy = (1.0f - std::fabs(x)) * (y >= 0.0f ? 1.0f : -1.0f);
        n.x = fx;
        n.y = fy;
    }
    return glm::normalize(n);
}

}
}

#endif
