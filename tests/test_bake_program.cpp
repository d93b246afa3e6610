// osgreliefbake as a user runs it: exit status, the asset it writes, nothing left on failure.
#include <osgRelief/ReliefAsset>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sys/wait.h>

namespace fs = std::filesystem;

namespace {

struct Dir
{
    fs::path path = fs::temp_directory_path() / ("osgrelief_bakeprog_" + std::to_string(::getpid()));
    Dir() { fs::create_directories(path / "out"); }
    ~Dir() { fs::remove_all(path); }
};

int run(const std::string& args)
{
    const std::string cmd = std::string(OSGRELIEFBAKE) + " " + args + " > /dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The same, keeping what it printed (stdout and stderr).
int runCapturing(const std::string& args, std::string& output)
{
    const fs::path log = fs::temp_directory_path() / ("osgrelief_bakeprog_out_" + std::to_string(::getpid()));
    const std::string cmd = std::string(OSGRELIEFBAKE) + " " + args + " > " + log.string() + " 2>&1";
    const int status = std::system(cmd.c_str());
    std::ifstream in(log);
    output.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    fs::remove(log);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// An L-shaped building of two overlapping boxes, as OBJ (read by OSG's own obj plugin).
void writeObj(const fs::path& p)
{
    std::ofstream o(p);
    int base = 0;
    auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1) {
        for (double z : {z0, z1})
            for (auto xy : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}) o << "v " << xy.first << " " << xy.second << " " << z << "\n";
        const int f[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
        for (const auto& q : f)
            o << "f " << base + q[0] + 1 << " " << base + q[1] + 1 << " " << base + q[2] + 1 << " " << base + q[3] + 1 << "\n";
        base += 8;
    };
    box(0, 0, 0, 4, 1, 3);
    box(0, 1, 0, 1, 3, 1.5);
}

}

TEST(BakeProgram, BakesAnObjIntoAnAssetThatRecordsItsSource)
{
    Dir d;
    writeObj(d.path / "lshape.obj");
    const fs::path out = d.path / "out" / "lshape.relief";
    ASSERT_EQ(run((d.path / "lshape.obj").string() + " " + out.string() +
                  " --depth-res 64 --color-res 64 --methods robust,maxmip --epsilon 0.02"),
              0);
    osgRelief::ReliefAsset asset;
    std::string error;
    ASSERT_TRUE(osgRelief::readReliefAsset(out.string(), asset, error)) << error;
    EXPECT_EQ(asset.source, "../lshape.obj");
    // auto: the depth hull, which looks like the mesh from below too (a single box view cannot).
    EXPECT_EQ(asset.combine, osgRelief::ReliefAsset::Combine::Intersection);
    EXPECT_GE(asset.views.size(), 6u);
    EXPECT_EQ(asset.views[0].heights.width(), 64);
    EXPECT_EQ(asset.views[0].radiusEpsilon, 0.02);
    EXPECT_FALSE(asset.views[0].radius.empty());
    // cube6 on request, 8-bit, binary and exact only: no radius.
    ASSERT_EQ(run((d.path / "lshape.obj").string() + " " + out.string() +
                  " --layout cube6 --depth-res 32 --color-res 0 --methods binary,exact --quantize8 --quiet"),
              0);
    ASSERT_TRUE(osgRelief::readReliefAsset(out.string(), asset, error)) << error;
    EXPECT_EQ(asset.views.size(), 6u);
    EXPECT_TRUE(asset.views[0].radius.empty());
    EXPECT_TRUE(asset.views[0].colorRGBA.empty());
}

TEST(BakeProgram, FailsCleanlyAndLeavesNothing)
{
    Dir d;
    writeObj(d.path / "lshape.obj");
    const fs::path out = d.path / "out" / "x.relief";
    EXPECT_EQ(run(""), 2);
    EXPECT_EQ(run((d.path / "lshape.obj").string() + " " + out.string() + " --layout pyramid"), 2);
    EXPECT_EQ(run((d.path / "lshape.obj").string() + " " + out.string() + " --depth-res 1"), 2);
    EXPECT_EQ(run((d.path / "lshape.obj").string() + " " + out.string() + " --methods binary,fast"), 2);
    EXPECT_EQ(run((d.path / "lshape.obj").string() + " " + out.string() + " --frustum 1,2,3"), 2);
    EXPECT_EQ(run((d.path / "missing.obj").string() + " " + out.string()), 1);
    // An unreadable input says why: missing, no plugin for its kind, or refused by its plugin.
    std::string said;
    EXPECT_EQ(runCapturing((d.path / "missing.obj").string() + " " + out.string(), said), 1);
    EXPECT_NE(said.find("missing.obj: cannot read it (no such file)"), std::string::npos) << said;
    { std::ofstream(d.path / "model.xyzzy") << "x"; }
    EXPECT_EQ(runCapturing((d.path / "model.xyzzy").string() + " " + out.string(), said), 1);
    EXPECT_NE(said.find("no osgDB plugin reads .xyzzy files here"), std::string::npos) << said;
    EXPECT_FALSE(fs::exists(out));
    // Outputs that cannot be written are refused before anything is read or baked.
    const std::string obj = (d.path / "lshape.obj").string();
    EXPECT_EQ(runCapturing(obj + " " + (d.path / "no" / "dir" / "x.relief").string(), said), 2);
    EXPECT_NE(said.find("no/dir does not exist"), std::string::npos) << said;
    EXPECT_EQ(said.find("reading"), std::string::npos) << "refused before reading the input: " << said;
    EXPECT_EQ(runCapturing(obj + " " + (d.path / "out" / "x.osgt").string(), said), 2);
    EXPECT_NE(said.find("x.osgt: not a .relief name"), std::string::npos) << said;
    EXPECT_EQ(runCapturing(obj + " " + out.string() + " --layout frustum", said), 2);
    EXPECT_NE(said.find("--layout frustum needs --frustum"), std::string::npos) << said;
    EXPECT_TRUE(fs::is_empty(d.path / "out"));
    std::ofstream(d.path / "out" / "ro.relief") << "keep";
    fs::permissions(d.path / "out" / "ro.relief", fs::perms::owner_read);
    EXPECT_EQ(runCapturing(obj + " " + (d.path / "out" / "ro.relief").string(), said), 2);
    EXPECT_NE(said.find("ro.relief: exists and is read-only"), std::string::npos) << said;
    EXPECT_EQ(fs::file_size(d.path / "out" / "ro.relief"), 4u);
    fs::remove(d.path / "out" / "ro.relief");
    // A frustum that misses the object bakes nothing and says so.
    EXPECT_EQ(run((d.path / "lshape.obj").string() + " " + out.string() + " --layout frustum --frustum 100,100,100,1,0,0,0,1,0,0,0,1,1,1"),
              1);
    EXPECT_TRUE(fs::is_empty(d.path / "out"));
}

// The options come from osg::ArgumentParser and are listed by osg::ApplicationUsage (osgviewer's
// format); a misspelt one is refused by name, a missing value too, and the last of a repeated
// option counts.
TEST(BakeProgram, HelpListsTheOptionsAndAMisspeltOneIsRefusedByName)
{
    std::string said;
    EXPECT_EQ(runCapturing("--help", said), 0);
    for (const char* option : {"--layout <L>", "--depth-res <N>", "--color-res <N>", "--strict", "--quiet"})
        EXPECT_NE(said.find(option), std::string::npos) << option << " missing from:\n" << said;
    Dir d;
    writeObj(d.path / "lshape.obj");
    const std::string obj = (d.path / "lshape.obj").string(), out = (d.path / "out" / "l.relief").string();
    EXPECT_EQ(runCapturing(obj + " " + out + " --depthres 64", said), 2);
    EXPECT_NE(said.find("unknown option '--depthres'"), std::string::npos) << said;
    EXPECT_EQ(runCapturing(obj + " " + out + " --epsilon -0.5", said), 2);
    EXPECT_NE(said.find("--epsilon expects a number in [0, 1], got '-0.5'"), std::string::npos) << said;
    EXPECT_EQ(runCapturing(obj + " " + out + " --depth-res", said), 2);
    EXPECT_NE(said.find("--depth-res needs a value"), std::string::npos) << said;
    // An option where a value should be is not taken for the value.
    EXPECT_EQ(runCapturing(obj + " " + out + " --layout --quiet", said), 2);
    EXPECT_NE(said.find("--layout needs a value, got the option --quiet"), std::string::npos) << said;
    EXPECT_TRUE(fs::is_empty(d.path / "out"));
    ASSERT_EQ(run(obj + " " + out + " --depth-res 8 --depth-res 32 --color-res 0 --layout box --quiet"), 0);
    osgRelief::ReliefAsset asset;
    std::string error;
    ASSERT_TRUE(osgRelief::readReliefAsset(out, asset, error)) << error;
    EXPECT_EQ(asset.views[0].heights.width(), 32) << "the last --depth-res counts";
}
