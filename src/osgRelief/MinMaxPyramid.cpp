#include <osgRelief/MinMaxPyramid>
#include <osgRelief/Heightfield>

#include <algorithm>
#include <cmath>

namespace osgRelief {

MinMaxPyramid::MinMaxPyramid(const Heightfield& field)
    : _cellsX(field.width() + 1), _cellsY(field.height() + 1)
{
    Level base;
    base.nx = _cellsX;
    base.ny = _cellsY;
    base.min.resize(std::size_t(base.nx) * base.ny);
    base.max.resize(base.min.size());
    for (int j = 0; j < base.ny; ++j)
        for (int i = 0; i < base.nx; ++i)
        {
            const int cx = i - 1, cy = j - 1;
            const float a = field.clampedAt(cx, cy), b = field.clampedAt(cx + 1, cy);
            const float c = field.clampedAt(cx, cy + 1), d = field.clampedAt(cx + 1, cy + 1);
            base.min[std::size_t(j) * base.nx + i] = std::min({a, b, c, d});
            base.max[std::size_t(j) * base.nx + i] = std::max({a, b, c, d});
        }
    _levels.push_back(std::move(base));
    while (_levels.back().nx > 1 || _levels.back().ny > 1)
    {
        const Level& fine = _levels.back();
        Level coarse;
        coarse.nx = (fine.nx + 1) / 2;
        coarse.ny = (fine.ny + 1) / 2;
        coarse.min.resize(std::size_t(coarse.nx) * coarse.ny);
        coarse.max.resize(coarse.min.size());
        for (int j = 0; j < coarse.ny; ++j)
            for (int i = 0; i < coarse.nx; ++i)
            {
                float lo = fine.min[std::size_t(2 * j) * fine.nx + 2 * i];
                float hi = fine.max[std::size_t(2 * j) * fine.nx + 2 * i];
                for (int dj = 0; dj < 2; ++dj)
                    for (int di = 0; di < 2; ++di)
                    {
                        const int fi = 2 * i + di, fj = 2 * j + dj;
                        if (fi >= fine.nx || fj >= fine.ny) continue;
                        lo = std::min(lo, fine.min[std::size_t(fj) * fine.nx + fi]);
                        hi = std::max(hi, fine.max[std::size_t(fj) * fine.nx + fi]);
                    }
                coarse.min[std::size_t(j) * coarse.nx + i] = lo;
                coarse.max[std::size_t(j) * coarse.nx + i] = hi;
            }
        _levels.push_back(std::move(coarse));
    }
}

void MinMaxPyramid::bound(double x0, double x1, double y0, double y1, float& lo, float& hi) const
{
    // Cells whose closed square meets the rectangle; a cell touching only along an edge shares
    // that edge's values with its neighbour, so it can be left out.
    auto range = [](double a, double b, int cells, int& i0, int& i1) {
        // Cell cx covers [cx, cx+1] for cx in [-1, cells-2]; stored at index cx + 1.
        const double lo = std::clamp(a, -1.0, double(cells - 2));
        const double hi = std::clamp(b, -1.0, double(cells - 1));
        const int c0 = int(std::floor(lo));
        const int c1 = std::clamp(int(std::ceil(hi)) - 1, c0, cells - 2);
        i0 = c0 + 1;
        i1 = c1 + 1;
    };
    int i0, i1, j0, j1;
    range(x0, x1, _cellsX, i0, i1);
    range(y0, y1, _cellsY, j0, j1);

    int level = 0;
    if ((i1 - i0 + 1) * (j1 - j0 + 1) > 16)
        while ((i1 >> level) - (i0 >> level) > 1 || (j1 >> level) - (j0 >> level) > 1) ++level;
    const Level& l = _levels[level];
    lo = 2.0f;
    hi = -1.0f;
    for (int j = j0 >> level; j <= (j1 >> level); ++j)
        for (int i = i0 >> level; i <= (i1 >> level); ++i)
        {
            lo = std::min(lo, l.min[std::size_t(j) * l.nx + i]);
            hi = std::max(hi, l.max[std::size_t(j) * l.nx + i]);
        }
}

std::size_t MinMaxPyramid::bytes() const
{
    std::size_t n = 0;
    for (const Level& l : _levels) n += (l.min.size() + l.max.size()) * sizeof(float);
    return n;
}

}
