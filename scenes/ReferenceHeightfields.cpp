#include "ReferenceHeightfields.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace osgReliefScenes {

namespace {

// Hash of an integer lattice point to [0, 1): value noise needs no tables.
double lattice(int x, int y, std::uint32_t seed)
{
    std::uint32_t h = std::uint32_t(x) * 0x8da6b343u ^ std::uint32_t(y) * 0xd8163841u ^ seed * 0xcb1ab31fu;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return (h & 0xffffffu) / double(0x1000000);
}

double valueNoise(double x, double y, std::uint32_t seed)
{
    const int ix = int(std::floor(x)), iy = int(std::floor(y));
    const double fx = x - ix, fy = y - iy;
    const double sx = fx * fx * (3.0 - 2.0 * fx), sy = fy * fy * (3.0 - 2.0 * fy);
    const double a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
    const double c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
    return (a + (b - a) * sx) * (1.0 - sy) + (c + (d - c) * sx) * sy;
}

}

osgRelief::Heightfield terrain(int resolution, std::uint32_t seed)
{
    osgRelief::Heightfield f(resolution, resolution);
    for (int j = 0; j < resolution; ++j)
        for (int i = 0; i < resolution; ++i)
        {
            const double u = (i + 0.5) / resolution, v = (j + 0.5) / resolution;
            double sum = 0.0, amp = 0.5, freq = 4.0;
            for (int o = 0; o < 6; ++o, amp *= 0.5, freq *= 2.0)
                sum += amp * valueNoise(u * freq, v * freq, seed + o);
            // sum is in [0, 1 - 1/64]; taper toward the sides so the zero border is no cliff.
            const double edge = std::min({u, v, 1.0 - u, 1.0 - v});
            const double taper = std::clamp(edge / 0.04, 0.0, 1.0);
            f.at(i, j) = float(std::clamp(0.9 * sum * taper, 0.0, 1.0));
        }
    f.clearBorder();
    return f;
}

osgRelief::Heightfield grid(int resolution)
{
    osgRelief::Heightfield f(resolution, resolution);
    // Wall k covers texels [start, start + count) around k/8 of the side, at every resolution.
    const int count = std::max(1, resolution / 128);
    std::vector<char> wall(resolution, 0);
    for (int k = 1; k < 8; ++k)
    {
        const int start = int(std::floor(k * resolution / 8.0)) - count / 2;
        for (int i = start; i < start + count; ++i)
            if (i >= 0 && i < resolution) wall[i] = 1;
    }
    for (int j = 0; j < resolution; ++j)
        for (int i = 0; i < resolution; ++i) f.at(i, j) = (wall[i] || wall[j]) ? 1.0f : 0.0f;
    f.clearBorder();
    return f;
}

osgRelief::Heightfield needles(int resolution, std::uint32_t seed)
{
    osgRelief::Heightfield f(resolution, resolution);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pos(0.03, 0.97), height(0.3, 1.0);
    for (int n = 0; n < 300; ++n)
    {
        const double u = pos(rng), v = pos(rng);
        const float h = float(height(rng));
        const int i = std::clamp(int(u * resolution), 1, std::max(1, resolution - 2));
        const int j = std::clamp(int(v * resolution), 1, std::max(1, resolution - 2));
        f.at(i, j) = std::max(f.at(i, j), h);
    }
    f.clearBorder();
    return f;
}

const std::vector<std::string>& referenceNames()
{
    static const std::vector<std::string> names = {"terrain", "grid", "needles"};
    return names;
}

osgRelief::Heightfield reference(const std::string& name, int resolution, std::uint32_t seed)
{
    if (name == "terrain") return terrain(resolution, seed);
    if (name == "grid") return grid(resolution);
    if (name == "needles") return needles(resolution, seed);
    throw std::invalid_argument("unknown reference heightfield '" + name + "' (expected terrain, grid or needles)");
}

}
