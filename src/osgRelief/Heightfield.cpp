#include <osgRelief/Heightfield>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace osgRelief {

Heightfield::Heightfield(int width, int height, float fill)
    : _width(width), _height(height)
{
    if (width < 1 || height < 1)
    {
        std::ostringstream msg;
        msg << "osgRelief::Heightfield: size " << width << "x" << height << " is invalid (both must be >= 1)";
        throw std::invalid_argument(msg.str());
    }
    _heights.assign(std::size_t(width) * std::size_t(height), fill);
}

double Heightfield::sample(double x, double y) const
{
    // Clamp before flooring so coordinates far outside (or huge) stay finite and in range.
    const double cx = std::clamp(x, 0.0, double(_width - 1));
    const double cy = std::clamp(y, 0.0, double(_height - 1));
    const int i = std::min(int(cx), _width - 2 < 0 ? 0 : _width - 2);
    const int j = std::min(int(cy), _height - 2 < 0 ? 0 : _height - 2);
    const double fx = cx - i, fy = cy - j;
    const double h00 = clampedAt(i, j), h10 = clampedAt(i + 1, j);
    const double h01 = clampedAt(i, j + 1), h11 = clampedAt(i + 1, j + 1);
    return (h00 * (1.0 - fx) + h10 * fx) * (1.0 - fy) + (h01 * (1.0 - fx) + h11 * fx) * fy;
}

void Heightfield::clearBorder()
{
    for (int i = 0; i < _width; ++i) { at(i, 0) = 0.0f; at(i, _height - 1) = 0.0f; }
    for (int j = 0; j < _height; ++j) { at(0, j) = 0.0f; at(_width - 1, j) = 0.0f; }
}

bool Heightfield::hasZeroBorder() const
{
    for (int i = 0; i < _width; ++i)
        if (at(i, 0) != 0.0f || at(i, _height - 1) != 0.0f) return false;
    for (int j = 0; j < _height; ++j)
        if (at(0, j) != 0.0f || at(_width - 1, j) != 0.0f) return false;
    return true;
}

float Heightfield::maxHeight() const
{
    return *std::max_element(_heights.begin(), _heights.end());
}

std::string Heightfield::validate() const
{
    for (int j = 0; j < _height; ++j)
        for (int i = 0; i < _width; ++i)
        {
            const float h = at(i, j);
            if (!std::isfinite(h) || h < 0.0f || h > 1.0f)
            {
                std::ostringstream msg;
                msg << "height at texel (" << i << ", " << j << ") is " << h << ", expected a finite value in [0, 1]";
                return msg.str();
            }
        }
    return std::string();
}

Heightfield Heightfield::transposed() const
{
    Heightfield t(_height, _width);
    for (int j = 0; j < _height; ++j)
        for (int i = 0; i < _width; ++i) t.at(j, i) = at(i, j);
    return t;
}

}
