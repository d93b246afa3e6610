#include <osgRelief/ShaderSource>

#include <osg/Notify>
#include <osg/Shader>
#include <osgDB/ReadFile>

#include <map>

namespace osgRelief {
namespace detail {
const std::map<std::string, std::string>& embeddedShaders();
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
    // osgDB reads an override through its glsl plugin, on the data path and the caller's paths.
    const std::string file = "osgRelief/shaders/" + name;
    osg::ref_ptr<osg::Shader> shader = osgDB::readRefShaderFileWithFallback(osg::Shader::UNDEFINED, file, options, found->second.c_str());
    if (!shader || shader->getFileName().empty()) return found->second;
    if (shader->getShaderSource().empty())
    {
        OSG_WARN << "osgRelief: shader override " << shader->getFileName() << " is empty or could not be read; using the built-in "
                 << name << std::endl;
        return found->second;
    }
    OSG_INFO << "osgRelief: shader " << name << " from " << shader->getFileName() << std::endl;
    return shader->getShaderSource();
}

}
