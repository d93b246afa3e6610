#include <osgRelief/ReliefProjection>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_inverse.hpp>
#include <glm/matrix.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace osgRelief {

namespace {

std::string str(const glm::dvec3& v)
{
    std::ostringstream s;
    s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
    return s.str();
}

void require(bool ok, const std::string& what)
{
    if (!ok) throw std::invalid_argument("osgRelief::ReliefProjection: " + what);
}

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}

ReliefProjection::ReliefProjection(Kind kind, const glm::dmat4& toNormalized)
    : _kind(kind), _toNormalized(toNormalized), _toWorld(glm::inverse(toNormalized))
{
}

ReliefProjection ReliefProjection::box(const glm::dvec3& min, const glm::dvec3& max)
{
    require(finite(min) && finite(max), "box corners " + str(min) + " and " + str(max) + " must be finite");
    const glm::dvec3 e = max - min;
    require(e.x > 0.0 && e.y > 0.0 && e.z > 0.0,
            "box extent " + str(e) + " must be positive on every axis (pad a flat object before baking it)");
    return orthographic(min, {e.x, 0, 0}, {0, e.y, 0}, {0, 0, e.z});
}

ReliefProjection ReliefProjection::orthographic(const glm::dvec3& origin, const glm::dvec3& uEdge,
                                                const glm::dvec3& vEdge, const glm::dvec3& wEdge)
{
    require(finite(origin) && finite(uEdge) && finite(vEdge) && finite(wEdge), "orthographic view needs finite vectors");
    glm::dmat4 toWorld(glm::dvec4(uEdge, 0.0), glm::dvec4(vEdge, 0.0), glm::dvec4(wEdge, 0.0), glm::dvec4(origin, 1.0));
    const double scale = glm::length(uEdge) * glm::length(vEdge) * glm::length(wEdge);
    const double det = glm::determinant(glm::dmat3(uEdge, vEdge, wEdge));
    require(scale > 0.0 && std::fabs(det) > 1e-12 * scale,
            "orthographic edges " + str(uEdge) + ", " + str(vEdge) + ", " + str(wEdge) + " span no volume");
    return ReliefProjection(Kind::Orthographic, glm::inverse(toWorld));
}

ReliefProjection ReliefProjection::reverseFrustum(const glm::dvec3& baseCentre, const glm::dvec3& uEdge,
                                                  const glm::dvec3& vEdge, const glm::dvec3& normal,
                                                  double apexDistance, double height)
{
    require(finite(baseCentre) && finite(uEdge) && finite(vEdge) && finite(normal), "frustum needs finite vectors");
    require(apexDistance > 0.0 && std::isfinite(apexDistance), "frustum apexDistance must be positive, got " + std::to_string(apexDistance));
    require(height > 0.0 && std::isfinite(height), "frustum height must be positive, got " + std::to_string(height));
    const double lu = glm::length(uEdge), lv = glm::length(vEdge), ln = glm::length(normal);
    require(lu > 0.0 && lv > 0.0 && ln > 0.0, "frustum edges " + str(uEdge) + ", " + str(vEdge) + " and normal " + str(normal) + " must be non-zero");
    const glm::dvec3 eu = uEdge / lu, ev = vEdge / lv, n = normal / ln;
    require(std::fabs(glm::dot(eu, ev)) < 1e-9 && std::fabs(glm::dot(eu, n)) < 1e-9 && std::fabs(glm::dot(ev, n)) < 1e-9,
            "frustum edges " + str(uEdge) + ", " + str(vEdge) + " and normal " + str(normal) + " must be orthogonal");

    // Local frame at the apex: (lu, lv, d) with d the distance along n.
    const glm::dvec3 apex = baseCentre - apexDistance * n;
    glm::dmat4 toLocal(1.0);
    for (int c = 0; c < 3; ++c)
    {
        toLocal[c][0] = eu[c];
        toLocal[c][1] = ev[c];
        toLocal[c][2] = n[c];
    }
    toLocal[3] = glm::dvec4(-glm::dot(eu, apex), -glm::dot(ev, apex), -glm::dot(n, apex), 1.0);

    const double d0 = apexDistance, d1 = apexDistance + height;
    const double k = d1 / (d1 - d0);
    // Rows: u d = lu d0 / |U| + d / 2, v d likewise, w d = k (d - d0), and the homogeneous d.
    glm::dmat4 persp(0.0);
    persp[0][0] = d0 / lu;
    persp[2][0] = 0.5;
    persp[1][1] = d0 / lv;
    persp[2][1] = 0.5;
    persp[2][2] = k;
    persp[3][2] = -k * d0;
    persp[2][3] = 1.0;
    return ReliefProjection(Kind::Perspective, persp * toLocal);
}

glm::dvec3 ReliefProjection::toNormalized(const glm::dvec3& world) const
{
    const glm::dvec4 h = _toNormalized * glm::dvec4(world, 1.0);
    return glm::dvec3(h) / h.w;
}

glm::dvec3 ReliefProjection::toWorld(const glm::dvec3& uvw) const
{
    const glm::dvec4 h = _toWorld * glm::dvec4(uvw, 1.0);
    return glm::dvec3(h) / h.w;
}

bool ReliefProjection::toNormalizedRay(const glm::dvec3& worldOrigin, const glm::dvec3& worldDirection, Ray& ray) const
{
    const glm::dvec4 Y = _toNormalized * glm::dvec4(worldOrigin, 1.0);
    const glm::dvec4 Z = _toNormalized * glm::dvec4(worldDirection, 0.0);
    if (!(std::fabs(Y.w) > 1e-300) || !finite(glm::dvec3(Y)) || !finite(glm::dvec3(Z))) return false;
    // Derivative of the image point along the ray: keeps the orientation of the world ray.
    ray.origin = glm::dvec3(Y) / Y.w;
    ray.direction = (glm::dvec3(Z) * Y.w - glm::dvec3(Y) * Z.w) / (Y.w * Y.w);
    return finite(ray.origin) && finite(ray.direction);
}

double ReliefProjection::worldParameter(const glm::dvec3& uvw, const glm::dvec3& worldOrigin,
                                        const glm::dvec3& worldDirection) const
{
    const glm::dvec3 p = toWorld(uvw);
    return glm::dot(p - worldOrigin, worldDirection) / glm::dot(worldDirection, worldDirection);
}

double ReliefProjection::windowDepth(const glm::dvec3& world, const glm::dmat4& viewProjection)
{
    const glm::dvec4 c = viewProjection * glm::dvec4(world, 1.0);
    return 0.5 * (c.z / c.w) + 0.5;
}

}
