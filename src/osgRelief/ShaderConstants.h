// What the C++ side and relief.frag must agree on, in one place (doc/design.md, Rendering). The
// shader gets each as a define that shaderSource() puts after its #version line, so no value is
// written twice. Internal: not installed.
#pragma once

#include <osgRelief/Intersection>

#include <string>

namespace osgRelief::detail {

/** The method ReliefImposter draws with unless told otherwise (and the shader's default). */
constexpr Method kDefaultMethod = Method::MaxMip;
/** The DDA-style loops' hard bound is 2 (W + H) + this (iterationBound()). */
constexpr int kIterationSlack = 16;
/** The max pyramid's levels the shader reads (osgRelief_levelRow[]). */
constexpr int kPyramidLevelCap = 16;
/** The robust walk's final bisection: at most this many steps, down to this many texels. */
constexpr int kRobustBinarySteps = 20;
constexpr double kRobustTolerance = 1.0 / 64.0;
/** The 4x4 ordered-dither matrix of the cross-fade, row y, column x. */
constexpr int kBayer[16] = {0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5};

/** The lines of "#define OSGRELIEF_..." that carry the above (and the method codes, and
  * kGroundHeight) into GLSL. */
std::string shaderConstantDefines();

}
