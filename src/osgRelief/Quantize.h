// Internal to libosgRelief: the fixed-point encodings the .relief file stores and the imposter
// uploads (doc/design.md, "The asset"), one definition for both, so that an asset drawn as it
// was baked and as it was read back gives the same texels.
#ifndef OSGRELIEF_QUANTIZE_H
#define OSGRELIEF_QUANTIZE_H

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

/** A normal component as 8-bit signed normalized (OpenGL's decode: max(c / 127, -1)). */
inline std::int8_t normalSnorm8(float n) { return std::int8_t(std::lround(std::clamp(n, -1.0f, 1.0f) * 127.0f)); }

}
}

#endif
