// Google Benchmark: wall time per ray of each CPU method, 256^2 reference fields, rays from the
// 45-degree view of the unit box. Ratios within one run are what to compare.
#include <osgRelief/Heightfield>
#include <osgRelief/Intersection>
#include <osgRelief/MinMaxPyramid>
#include <osgRelief/SafetyRadius>

#include "ReferenceHeightfields.h"

#include <benchmark/benchmark.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <map>
#include <memory>

using namespace osgRelief;

namespace {

struct Scene
{
    Heightfield field;
    MinMaxPyramid pyramid;
    SafetyRadius radius;
    std::vector<Ray> rays;

    explicit Scene(const std::string& name)
        : field(osgReliefScenes::reference(name, 256)), pyramid(field), radius(SafetyRadius::compute(field))
    {
        const glm::dvec3 eye(0.5 + 3.0 * std::sin(M_PI / 4) * std::cos(M_PI / 6), 0.5 + 3.0 * std::sin(M_PI / 4) * std::sin(M_PI / 6),
                             0.5 + 3.0 * std::cos(M_PI / 4));
        for (int j = 0; j < 64; ++j)
            for (int i = 0; i < 64; ++i)
                rays.push_back({eye, glm::dvec3((i + 0.5) / 64.0, (j + 0.5) / 64.0, 0.0) - eye});
    }
};

const Scene& scene(const std::string& name)
{
    static std::map<std::string, std::unique_ptr<Scene>> cache;
    auto& s = cache[name];
    if (!s) s = std::make_unique<Scene>(name);
    return *s;
}

template <class Cast>
void run(benchmark::State& state, const std::string& name, Cast cast)
{
    const Scene& s = scene(name);
    std::size_t k = 0, fetches = 0;
    for (auto _ : state)
    {
        const Hit h = cast(s, s.rays[k]);
        fetches += h.fetches;
        benchmark::DoNotOptimize(h);
        k = (k + 1) % s.rays.size();
    }
    state.SetItemsProcessed(state.iterations());
    state.counters["fetches"] = benchmark::Counter(double(fetches) / state.iterations());
}

void registerAll()
{
    for (const std::string& name : osgReliefScenes::referenceNames())
    {
        benchmark::RegisterBenchmark(("binary/" + name).c_str(), [name](benchmark::State& st) {
            run(st, name, [](const Scene& s, const Ray& r) { return intersectBinary(s.field, r); });
        });
        benchmark::RegisterBenchmark(("exact/" + name).c_str(), [name](benchmark::State& st) {
            run(st, name, [](const Scene& s, const Ray& r) { return intersectExact(s.field, r); });
        });
        benchmark::RegisterBenchmark(("robust/" + name).c_str(), [name](benchmark::State& st) {
            run(st, name, [](const Scene& s, const Ray& r) { return intersectRobust(s.field, s.radius, r); });
        });
        benchmark::RegisterBenchmark(("analytic/" + name).c_str(), [name](benchmark::State& st) {
            run(st, name, [](const Scene& s, const Ray& r) { return intersectAnalytic(s.field, r); });
        });
        benchmark::RegisterBenchmark(("maxmip/" + name).c_str(), [name](benchmark::State& st) {
            run(st, name, [](const Scene& s, const Ray& r) { return intersectMaxMip(s.field, s.pyramid, r); });
        });
    }
}

}

int main(int argc, char** argv)
{
    registerAll();
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::AddCustomContext("renderer", "none (CPU reference)");
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
