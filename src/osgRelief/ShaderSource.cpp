#include <osgRelief/ShaderSource>
#include "ShaderConstants.h"

#include <osg/Notify>
#include <osg/Shader>
#include <osgDB/ReadFile>

#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>

namespace osgRelief {
namespace detail {
const std::map<std::string, std::string>& embeddedShaders();
}

// The CPU reference's defaults are the shader's fixed values.
static_assert(RobustParams{}.maxBinarySteps == detail::kRobustBinarySteps, "robust: binary steps differ between C++ and GLSL");
static_assert(RobustParams{}.binaryTolerance == detail::kRobustTolerance, "robust: tolerance differs between C++ and GLSL");

std::string detail::shaderConstantDefines()
{
    std::ostringstream d;
    d << std::setprecision(17);
    for (Method m : {Method::Binary, Method::Exact, Method::Robust, Method::Analytic, Method::MaxMip})
    {
        std::string upper = methodName(m);
        for (char& c : upper) c = char(std::toupper(static_cast<unsigned char>(c)));
        d << "#define OSGRELIEF_METHOD_" << upper << " " << int(m) << "\n";
    }
    d << "#define OSGRELIEF_DEFAULT_METHOD " << int(detail::kDefaultMethod) << "\n"
      << "#define OSGRELIEF_GROUND " << kGroundHeight << "\n"
      << "#define OSGRELIEF_ITERATION_SLACK " << detail::kIterationSlack << "\n"
      << "#define OSGRELIEF_LEVEL_CAP " << detail::kPyramidLevelCap << "\n"
      << "#define OSGRELIEF_ROBUST_BINARY_STEPS " << detail::kRobustBinarySteps << "\n"
      << "#define OSGRELIEF_ROBUST_TOLERANCE " << detail::kRobustTolerance << "\n"
      << "#define OSGRELIEF_BAYER ";
    for (int i = 0; i < 16; ++i) d << (i ? ", " : "") << detail::kBayer[i];
    d << "\n";
    return d.str();
}

namespace {
// The source with the shared constants after its #version line (GLSL wants that line first).
std::string withConstants(const std::string& source)
{
    const std::size_t eol = source.rfind("#version", 0) == 0 ? source.find('\n') : std::string::npos;
    if (eol == std::string::npos) return detail::shaderConstantDefines() + source;
    return source.substr(0, eol + 1) + detail::shaderConstantDefines() + source.substr(eol + 1);
}
}

std::string shaderSource(const std::string& name, const osgDB::Options* options)
{
    const auto& shaders = detail::embeddedShaders();
    const auto found = shaders.find(name);
    if (found == shaders.end())
    {
        OSG_WARN << "osgRelief: no shader named " << name << std::endl;
        return std::string();
    }
    // osgDB reads an override through its glsl plugin, on the data path and the caller's paths;
    // one lookup at a time (the bake and the city build imposters on several threads, and
    // osgDB's plugin loading is not safe to race).
    static std::mutex lookup;
    std::lock_guard<std::mutex> lock(lookup);
    const std::string file = "osgRelief/shaders/" + name;
    osg::ref_ptr<osg::Shader> shader = osgDB::readRefShaderFileWithFallback(osg::Shader::UNDEFINED, file, options, found->second.c_str());
    if (!shader || shader->getFileName().empty()) return withConstants(found->second);
    if (shader->getShaderSource().empty())
    {
        OSG_WARN << "osgRelief: shader override " << shader->getFileName() << " is empty or could not be read; using the built-in " << name
                 << std::endl;
        return withConstants(found->second);
    }
    OSG_INFO << "osgRelief: shader " << name << " from " << shader->getFileName() << std::endl;
    return withConstants(shader->getShaderSource());
}

}
