// Built against the installed osgRelief only: headers, library and CMake package.
#include <osgRelief/Heightfield>
#include <osgRelief/Intersection>
#include <osgRelief/Version>

#include <cstdio>
#include <cstring>

int main()
{
    osgRelief::Heightfield f(8, 8);
    f.at(4, 4) = 1.0f;
    const osgRelief::Hit h = osgRelief::intersectAnalytic(f, {{4.5 / 8, 4.5 / 8, 2.0}, {0, 0, -1}});
    std::printf("osgRelief %s: hit=%d w=%.3f\n", osgReliefGetVersion(), int(h.hit), h.uvw.z);
    return h.hit && h.uvw.z > 0.99 && std::strlen(osgReliefGetVersion()) > 0 ? 0 : 1;
}
