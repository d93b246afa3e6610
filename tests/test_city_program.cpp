// osgreliefcity as a user runs it on their own scene: a file opened, its objects wrapped and
// baked once into the cache, drawn headless and benchmarked; the procedural city exported as a
// file and read back draws the same frames; bad scenes get a message and a failing exit code.
#include "City.h"

#include <osg/Image>
#include <osg/MatrixTransform>
#include <osgDB/ReadFile>
#include <osgDB/WriteFile>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <sys/wait.h>

namespace fs = std::filesystem;

namespace {

struct TempDir
{
    fs::path path;
    explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / (name + "_" + std::to_string(::getpid())))
    {
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() { fs::remove_all(path); }
    std::string operator/(const std::string& f) const { return (path / f).string(); }
};

// The program's exit code; `output` gets its stdout and stderr.
int run(const std::string& args, std::string& output)
{
    const std::string cmd = std::string(OSGRELIEFCITY) + " " + args + " 2>&1";
    output.clear();
    FILE* p = ::popen(cmd.c_str(), "r");
    if (!p) return -1;
    std::array<char, 4096> buf;
    for (std::size_t n; (n = std::fread(buf.data(), 1, buf.size(), p)) > 0;) output.append(buf.data(), n);
    const int status = ::pclose(p);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// "frame k: ... M mesh, I imposter" for every frame, in order.
std::vector<std::pair<int, int>> frameCounts(const std::string& output)
{
    std::vector<std::pair<int, int>> out;
    const std::regex line(R"(frame +\d+: +[0-9.]+ ms, (\d+) mesh, (\d+) imposter)");
    for (auto it = std::sregex_iterator(output.begin(), output.end(), line); it != std::sregex_iterator(); ++it)
        out.emplace_back(std::stoi((*it)[1]), std::stoi((*it)[2]));
    return out;
}

double psnr(const osg::Image& a, const osg::Image& b)
{
    double se = 0.0;
    const std::size_t n = a.getTotalSizeInBytes();
    for (std::size_t i = 0; i < n; ++i)
    {
        const double d = double(a.data()[i]) - double(b.data()[i]);
        se += d * d;
    }
    return se == 0.0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(255.0 * 255.0 * double(n) / se);
}

// A user's scene: two building meshes from the city's generator, placed 6 and 3 times.
std::string writeScene(const TempDir& dir)
{
    osg::ref_ptr<osg::Group> root = new osg::Group;
    for (int a = 0; a < 2; ++a)
    {
        osg::ref_ptr<osg::Node> mesh = osgReliefScenes::buildArchetypeMesh(osgReliefScenes::archetypeParams(a));
        for (int k = 0; k < (a == 0 ? 6 : 3); ++k)
        {
            osg::ref_ptr<osg::MatrixTransform> t = new osg::MatrixTransform(osg::Matrix::translate(45.0 * k, 60.0 * a, 0.0));
            t->addChild(mesh.get());
            root->addChild(t.get());
        }
    }
    const std::string file = dir / "street.osgb";
    EXPECT_TRUE(osgDB::writeNodeFile(*root, file));
    return file;
}

const std::string kQuickBake = " --layout box6 --depth-res 32 --color-res 32 --threshold 60 --width 160 --height 90";

}

TEST(CityProgram, OpensAUsersSceneWrapsItsObjectsAndBakesThemOnce)
{
    TempDir dir("osgrelief_cityprog_scene");
    const std::string scene = writeScene(dir);
    std::string out;
    const std::string args = scene + kQuickBake + " --headless --frames 8 --cache " + (dir / "cache") + " --out " + (dir / "a.png");
    ASSERT_EQ(run(args, out), 0) << out;
    EXPECT_NE(out.find("street.osgb: 9 ReliefLODs (2 imposters, 2 baked, 0 from the cache, 0 failed)"), std::string::npos) << out;
    const auto first = frameCounts(out);
    ASSERT_EQ(first.size(), 8u) << out;
    // Along the default path over the scene's bounds, both are drawn: some frames show meshes,
    // some imposters, and every frame draws all nine objects or fewer (out of view).
    int meshes = 0, imposters = 0;
    for (const auto& f : first)
    {
        meshes += f.first;
        imposters += f.second;
        EXPECT_LE(f.first + f.second, 9);
    }
    EXPECT_GT(meshes, 0) << out;
    EXPECT_GT(imposters, 0) << out;
    EXPECT_TRUE(fs::exists(dir / "a.png"));

    // Again: everything from the cache, the same frames.
    ASSERT_EQ(run(args, out), 0) << out;
    EXPECT_NE(out.find("9 ReliefLODs (2 imposters, 0 baked, 2 from the cache"), std::string::npos) << out;
    EXPECT_EQ(frameCounts(out), first);

    // The benchmark on it: always-mesh is the reference, automatic is compared with it.
    ASSERT_EQ(run(scene + kQuickBake + " --bench --frames 3 --supersample 1 --cache " + (dir / "cache") + " --markdown " + (dir / "b.md") +
                      " --out " + (dir / "b.png"),
                  out),
              0)
        << out;
    EXPECT_NE(out.find("Scene benchmark: street.osgb: 9 ReliefLODs"), std::string::npos) << out;
    EXPECT_NE(out.find("| 1x1 | auto |"), std::string::npos) << out;
    EXPECT_TRUE(fs::exists(dir / "b.md"));

    // Drawn as it is: no ReliefLOD, every frame meshes only.
    ASSERT_EQ(run(scene + kQuickBake + " --no-wrap --headless --frames 3 --out " + (dir / "c.png"), out), 0) << out;
    EXPECT_NE(out.find("has no ReliefLODs; it is drawn as it is"), std::string::npos) << out;
    for (const auto& f : frameCounts(out)) EXPECT_EQ(f.second, 0) << out;
}

// --paged on a file: its parts on a grid of PagedLODs that the pager loads near the eye; the
// scene is drawn as the unpaged one is where its tiles are loaded, and the far ones are not.
TEST(CityProgram, AUsersSceneIsPagedInTiles)
{
    TempDir dir("osgrelief_cityprog_paged");
    const std::string scene = writeScene(dir);
    std::string out;
    const std::string args = scene + kQuickBake + " --headless --frames 8 --cache " + (dir / "cache") + " --out " + (dir / "p.png");
    ASSERT_EQ(run(args, out), 0) << out;
    const auto whole = frameCounts(out);
    ASSERT_EQ(run(args + " --paged --tile-size 50 --page-range 120", out), 0) << out;
    EXPECT_TRUE(std::regex_search(out, std::regex(R"(paged in [2-9] tiles 50 wide, loaded within 120)"))) << out;
    const auto paged = frameCounts(out);
    ASSERT_EQ(paged.size(), whole.size()) << out;
    int fewer = 0;
    for (std::size_t k = 0; k < paged.size(); ++k)
    {
        EXPECT_LE(paged[k].first + paged[k].second, whole[k].first + whole[k].second) << "frame " << k;
        fewer += paged[k].first + paged[k].second < whole[k].first + whole[k].second;
    }
    EXPECT_GT(fewer, 0) << "the far tiles are not loaded in some frame\n" << out;
    EXPECT_EQ(run(args + " --paged --export " + (dir / "x.osgb"), out), 1) << out;
    EXPECT_NE(out.find("--paged tiles are made by this program"), std::string::npos) << out;
}

TEST(CityProgram, TheCityExportedAndReadBackDrawsTheSameFrames)
{
    TempDir dir("osgrelief_cityprog_export");
    std::string out;
    const std::string city = " --buildings 24 --archetypes 3 --threshold 60 --width 320 --height 180 --depth-res 32 --color-res 64 --cache " +
                             (dir / "cache");
    ASSERT_EQ(run(city + " --headless --frames 6 --out " + (dir / "a.png") + " --export " + (dir / "city.osgb") + " --write-path " +
                      (dir / "city.path"),
                  out),
              0)
        << out;
    EXPECT_NE(out.find("exported 24 buildings"), std::string::npos) << out;
    const auto original = frameCounts(out);
    ASSERT_EQ(original.size(), 6u) << out;
    ASSERT_TRUE(fs::exists(dir / "city.osgb"));

    // Read back: its 24 ReliefLODs over 3 shared imposters, nothing wrapped again, the same
    // counts along the same path and the same pixels.
    ASSERT_EQ(run((dir / "city.osgb") + " --headless --frames 6 --width 320 --height 180 --path " + (dir / "city.path") + " --out " +
                      (dir / "b.png"),
                  out),
              0)
        << out;
    EXPECT_NE(out.find("city.osgb: 24 ReliefLODs (3 imposters)"), std::string::npos) << out;
    EXPECT_EQ(frameCounts(out), original) << out;
    osg::ref_ptr<osg::Image> a = osgDB::readRefImageFile(dir / "a.png"), b = osgDB::readRefImageFile(dir / "b.png");
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->getTotalSizeInBytes(), b->getTotalSizeInBytes());
    EXPECT_GE(psnr(*a, *b), 45.0);
}

TEST(CityProgram, BadScenesAreRefusedByName)
{
    TempDir dir("osgrelief_cityprog_bad");
    std::string out;
    EXPECT_EQ(run((dir / "missing.osgb") + " --headless --frames 1", out), 1) << out;
    EXPECT_NE(out.find("missing.osgb: cannot read it"), std::string::npos) << out;
    const std::string scene = writeScene(dir);
    EXPECT_EQ(run(scene + " --tile-blocks 2 --headless", out), 2) << out;
    EXPECT_NE(out.find("--tile-blocks sizes the procedural city's tiles; a scene's tiles are --tile-size wide"), std::string::npos) << out;
    EXPECT_EQ(run("--tile-size 10 --headless", out), 2) << out;
    EXPECT_NE(out.find("--tile-size sizes a scene's tiles"), std::string::npos) << out;
    EXPECT_EQ(run(scene + " " + scene, out), 2) << out;
    EXPECT_NE(out.find("one scene at most"), std::string::npos) << out;
    EXPECT_EQ(run("--layout auto --headless", out), 2) << out;
    EXPECT_NE(out.find("--layout auto is for a scene's objects"), std::string::npos) << out;
    // An unwritable export is refused before anything is drawn.
    EXPECT_EQ(run(scene + kQuickBake + " --headless --frames 1 --no-cache --export " + (dir / "no/such/dir/x.osgb"), out), 2) << out;
    EXPECT_NE(out.find("does not exist"), std::string::npos) << out;
}
