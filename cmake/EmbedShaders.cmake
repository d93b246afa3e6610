# Writes OUTPUT: a C++ source holding every shader in SHADERS (a ;-list of files) as a string,
# looked up by file name; the run-time override is in ShaderSource.cpp.
string(REPLACE "|" ";" SHADERS "${SHADERS}")
set(body "// Generated from shaders/ by cmake/EmbedShaders.cmake; do not edit.\n#include <map>\n#include <string>\n\nnamespace osgRelief { namespace detail {\nconst std::map<std::string, std::string>& embeddedShaders()\n{\n    static const std::map<std::string, std::string> shaders = {\n")
foreach(f IN LISTS SHADERS)
  file(READ "${f}" text)
  get_filename_component(name "${f}" NAME)
  string(APPEND body "        {\"${name}\", R\"osgrelief_glsl(${text})osgrelief_glsl\"},\n")
endforeach()
string(APPEND body "    };\n    return shaders;\n}\n} }\n")
file(WRITE "${OUTPUT}.tmp" "${body}")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
