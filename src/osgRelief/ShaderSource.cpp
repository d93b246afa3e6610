#include <osgRelief/ShaderSource>

#include <osg/Notify>
#include <osgDB/FileUtils>

#include <fstream>
#include <iterator>
#include <map>

namespace osgRelief {
namespace detail {
const std::map<std::string, std::string>& embeddedShaders();
}

std::string shaderSource(const std::string& name)
{
    const std::string file = osgDB::findDataFile("osgRelief/shaders/" + name);
    if (!file.empty())
    {
        std::ifstream in(file, std::ios::binary);
        std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        if (in.bad() || text.empty())
        {
            OSG_WARN << "osgRelief: shader override " << file << " could not be read; using the built-in " << name << std::endl;
        }
        else
        {
            OSG_INFO << "osgRelief: shader " << name << " from " << file << std::endl;
            return text;
        }
    }
    const auto& shaders = detail::embeddedShaders();
    const auto found = shaders.find(name);
    if (found == shaders.end())
    {
        OSG_WARN << "osgRelief: no shader named " << name << std::endl;
        return std::string();
    }
    return found->second;
}

}
