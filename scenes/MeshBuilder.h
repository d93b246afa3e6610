// Internal to the scene generators: triangles with normals and per-vertex colours.
#ifndef OSGRELIEF_SCENES_MESHBUILDER_H
#define OSGRELIEF_SCENES_MESHBUILDER_H

#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Math>

#include <cmath>
#include <string>
#include <utility>

namespace osgReliefScenes {

// Triangles with flat normals and per-vertex colours, in one geometry.
struct MeshBuilder
{
    osg::ref_ptr<osg::Vec3Array> v = new osg::Vec3Array;
    osg::ref_ptr<osg::Vec3Array> n = new osg::Vec3Array;
    osg::ref_ptr<osg::Vec4Array> c = new osg::Vec4Array;

    void tri(const osg::Vec3& a, const osg::Vec3& b, const osg::Vec3& d, const osg::Vec3& normal, const osg::Vec4& col)
    {
        for (const osg::Vec3* p : {&a, &b, &d})
        {
            v->push_back(*p);
            n->push_back(normal);
            c->push_back(col);
        }
    }
    // A planar quad a b c d, wound so that its normal points along `facing`.
    void quad(osg::Vec3 a, osg::Vec3 b, osg::Vec3 cc, osg::Vec3 d, const osg::Vec3& facing, const osg::Vec4& col)
    {
        osg::Vec3 normal = (b - a) ^ (d - a);
        if (normal * facing < 0.0f)
        {
            std::swap(b, d);
            normal = -normal;
        }
        normal.normalize();
        tri(a, b, cc, normal, col);
        tri(a, cc, d, normal, col);
    }
    // A box from its centre and three half-extent vectors (orthogonal).
    void box(const osg::Vec3& centre, const osg::Vec3& ax, const osg::Vec3& ay, const osg::Vec3& az, const osg::Vec4& col)
    {
        const osg::Vec3 axes[3] = {ax, ay, az};
        for (int k = 0; k < 3; ++k)
            for (float s : {-1.0f, 1.0f})
            {
                const osg::Vec3 f = axes[k] * s, u = axes[(k + 1) % 3], w = axes[(k + 2) % 3];
                const osg::Vec3 m = centre + f;
                quad(m - u - w, m + u - w, m + u + w, m - u + w, f, col);
            }
    }
    // An ellipsoid with smooth normals: centre, radii, slices x stacks quads.
    void ellipsoid(const osg::Vec3& centre, const osg::Vec3& radii, int slices, int stacks, const osg::Vec4& col)
    {
        auto at = [&](int i, int j, osg::Vec3& normal) {
            const double th = osg::PI * j / stacks, ph = 2.0 * osg::PI * i / slices;
            const osg::Vec3 d(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)), float(std::cos(th)));
            normal = osg::Vec3(d.x() / radii.x(), d.y() / radii.y(), d.z() / radii.z());
            normal.normalize();
            return centre + osg::Vec3(d.x() * radii.x(), d.y() * radii.y(), d.z() * radii.z());
        };
        for (int j = 0; j < stacks; ++j)
            for (int i = 0; i < slices; ++i)
            {
                osg::Vec3 na, nb, nc, nd;
                const osg::Vec3 a = at(i, j, na), b = at(i, j + 1, nb), c2 = at(i + 1, j + 1, nc), d = at(i + 1, j, nd);
                const osg::Vec3* ps[6] = {&a, &b, &c2, &a, &c2, &d};
                const osg::Vec3* ns[6] = {&na, &nb, &nc, &na, &nc, &nd};
                for (int k = 0; k < 6; ++k)
                {
                    v->push_back(*ps[k]);
                    n->push_back(*ns[k]);
                    c->push_back(col);
                }
            }
    }
    // A capped cylinder between two points, smooth sides.
    void tube(const osg::Vec3& from, const osg::Vec3& to, float radius, int segments, const osg::Vec4& col)
    {
        osg::Vec3 axis = to - from;
        const float length = axis.normalize();
        if (length <= 0.0f) return;
        osg::Vec3 side = std::fabs(axis.z()) < 0.9f ? axis ^ osg::Vec3(0, 0, 1) : axis ^ osg::Vec3(1, 0, 0);
        side.normalize();
        const osg::Vec3 up = side ^ axis;
        for (int i = 0; i < segments; ++i)
        {
            const double a0 = 2.0 * osg::PI * i / segments, a1 = 2.0 * osg::PI * (i + 1) / segments;
            const osg::Vec3 r0 = (side * float(std::cos(a0)) + up * float(std::sin(a0))), r1 = (side * float(std::cos(a1)) + up * float(std::sin(a1)));
            const osg::Vec3 p0 = from + r0 * radius, p1 = from + r1 * radius, q0 = to + r0 * radius, q1 = to + r1 * radius;
            const osg::Vec3* ps[6] = {&p0, &p1, &q1, &p0, &q1, &q0};
            const osg::Vec3 ns[6] = {r0, r1, r1, r0, r1, r0};
            for (int k = 0; k < 6; ++k)
            {
                v->push_back(*ps[k]);
                n->push_back(ns[k]);
                c->push_back(col);
            }
            tri(from, from + r1 * radius, from + r0 * radius, -axis, col);
            tri(to, to + r0 * radius, to + r1 * radius, axis, col);
        }
    }
    // A vertical cylinder, `segments` sides, with a top.
    void cylinder(const osg::Vec3& base, float radius, float height, int segments, const osg::Vec4& col)
    {
        const osg::Vec3 up(0, 0, height);
        for (int i = 0; i < segments; ++i)
        {
            const double a0 = 2.0 * osg::PI * i / segments, a1 = 2.0 * osg::PI * (i + 1) / segments;
            const osg::Vec3 p0 = base + osg::Vec3(std::cos(a0), std::sin(a0), 0) * radius;
            const osg::Vec3 p1 = base + osg::Vec3(std::cos(a1), std::sin(a1), 0) * radius;
            const osg::Vec3 mid = (p0 + p1) * 0.5f - base;
            quad(p0, p1, p1 + up, p0 + up, mid, col);
            tri(base + up, p0 + up, p1 + up, osg::Vec3(0, 0, 1), col);
        }
    }
};

// The builder's triangles as one geometry (VBOs) in a geode.
inline osg::ref_ptr<osg::Geode> toGeode(const MeshBuilder& m, const std::string& name)
{
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setVertexArray(m.v.get());
    g->setNormalArray(m.n.get(), osg::Array::BIND_PER_VERTEX);
    g->setColorArray(m.c.get(), osg::Array::BIND_PER_VERTEX);
    g->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 0, GLsizei(m.v->size())));
    g->setUseVertexBufferObjects(true);
    g->setUseDisplayList(false);
    osg::ref_ptr<osg::Geode> geode = new osg::Geode;
    geode->addDrawable(g.get());
    geode->setName(name);
    return geode;
}

}

#endif
