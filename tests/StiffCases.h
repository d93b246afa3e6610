// The stiff and extreme heightfields of doc/design.md, Measurement that apply to one heightfield.
#ifndef OSGRELIEF_TESTS_STIFFCASES_H
#define OSGRELIEF_TESTS_STIFFCASES_H

#include <osgRelief/Heightfield>

#include <random>
#include <string>
#include <vector>

namespace stiff {

struct Case
{
    std::string name;
    osgRelief::Heightfield field;
};

/** Random heights with a zero border. */
inline osgRelief::Heightfield random(int w, int h, unsigned seed)
{
    osgRelief::Heightfield f(w, h);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float& v : f.data()) v = u(rng);
    f.clearBorder();
    return f;
}

/** Paper Fig. 3: a saddle cell (peaks on one diagonal, zeros on the other) between texels 2 and 3. */
inline osgRelief::Heightfield saddle()
{
    osgRelief::Heightfield f(6, 6);
    f.at(2, 2) = 1.0f;
    f.at(3, 3) = 1.0f;
    return f;
}

inline std::vector<Case> cases(bool includeHuge)
{
    std::vector<Case> out;
    {
        osgRelief::Heightfield f(16, 16);
        for (int j = 1; j < 15; ++j)
            for (int i = 8; i < 15; ++i) f.at(i, j) = 1.0f;
        out.push_back({"cliff", f});
    }
    {
        osgRelief::Heightfield f(16, 16);
        f.at(7, 9) = 1.0f;
        f.at(3, 3) = 0.6f;
        out.push_back({"needle", f});
    }
    {
        osgRelief::Heightfield f(16, 16);
        for (int j = 1; j < 15; ++j)
            for (int i = 1; i < 15; ++i) f.at(i, j) = float((i + j) % 2);
        out.push_back({"checkerboard", f});
    }
    out.push_back({"saddle", saddle()});
    out.push_back({"constant0", osgRelief::Heightfield(16, 16, 0.0f)});
    {
        osgRelief::Heightfield f(16, 16, 1.0f);
        out.push_back({"constant1_noborder", f});
        f.clearBorder();
        out.push_back({"constant1", f});
    }
    out.push_back({"size1x1", osgRelief::Heightfield(1, 1, 0.0f)});
    out.push_back({"size1x1_full", osgRelief::Heightfield(1, 1, 1.0f)});
    out.push_back({"size2x2", osgRelief::Heightfield(2, 2, 0.0f)});
    out.push_back({"size2x2_full", osgRelief::Heightfield(2, 2, 0.7f)});
    out.push_back({"npot37x23", random(37, 23, 7)});
    out.push_back({"random16", random(16, 16, 3)});
    if (includeHuge)
    {
        osgRelief::Heightfield f = random(4096, 4096, 11);
        out.push_back({"random4096", f});
    }
    return out;
}

}

#endif
