/* osgRelief: relief-texture imposters for OpenSceneGraph. */
#ifndef OSGRELIEF_GLMOSG_H
#define OSGRELIEF_GLMOSG_H 1

// Internal, not installed: the one place where osg's and glm's vectors and matrices meet.
// Both store matrices the same way (OSG's row vectors times the matrix, glm's column-major
// matrix times column vectors: the same 16 numbers), so a matrix converts element for element.

#include <osg/Matrixd>
#include <osg/Matrixf>
#include <osg/Vec3d>
#include <osg/Vec4>

#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>

namespace osgRelief {
namespace detail {

inline glm::dvec3 toGlm(const osg::Vec3d& v) { return {v.x(), v.y(), v.z()}; }
inline glm::vec4 toGlm(const osg::Vec4& v) { return {v.x(), v.y(), v.z(), v.w()}; }
inline osg::Vec3d toOsg(const glm::dvec3& v) { return {v.x, v.y, v.z}; }
inline osg::Matrixd toOsg(const glm::dmat4& m) { return osg::Matrixd(glm::value_ptr(m)); }
inline osg::Matrixf toOsgf(const glm::dmat4& m) { return osg::Matrixf(toOsg(m)); }

}
}

#endif
