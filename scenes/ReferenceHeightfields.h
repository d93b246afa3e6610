// Reference heightfields of the cost/accuracy report (doc/design.md, Measurement). Each is a fixed,
// seeded description sampled at any resolution, so one scene can be compared across sizes.
#ifndef OSGRELIEF_SCENES_REFERENCEHEIGHTFIELDS_H
#define OSGRELIEF_SCENES_REFERENCEHEIGHTFIELDS_H

#include <osgRelief/Heightfield>

#include <cstdint>
#include <string>
#include <vector>

namespace osgReliefScenes {

/** fBm terrain: six octaves of value noise, tapered to 0 over the outer 4% of the square. */
osgRelief::Heightfield terrain(int resolution, std::uint32_t seed = 1);

/** A "grid" of thin full-height walls (1 texel, or 1/128 of the side if wider) every 1/8 of the
  * side, over an empty floor: full-height discontinuities between neighbouring texels. */
osgRelief::Heightfield grid(int resolution);

/** 300 single-texel needles of random height in [0.3, 1] at fixed random places. */
osgRelief::Heightfield needles(int resolution, std::uint32_t seed = 1);

/** "terrain", "grid", "needles". */
const std::vector<std::string>& referenceNames();

/** By name; throws std::invalid_argument naming the unknown one. */
osgRelief::Heightfield reference(const std::string& name, int resolution, std::uint32_t seed = 1);

}

#endif
