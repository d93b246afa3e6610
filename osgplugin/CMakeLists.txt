# osgDB plugins, built where OSG looks for them: OSG_LIBRARY_PATH=<build>/lib finds
# <build>/lib/osgPlugins-<version>/osgdb_<name>.so.
set(OSGRELIEF_PLUGIN_DIR osgPlugins-${OPENSCENEGRAPH_VERSION})
set(OSGRELIEF_PLUGIN_OUTPUT ${PROJECT_BINARY_DIR}/lib/${OSGRELIEF_PLUGIN_DIR} PARENT_SCOPE)

function(osgrelief_plugin name)
  add_library(osgdb_${name} MODULE ${ARGN})
  set_target_properties(osgdb_${name} PROPERTIES PREFIX ""
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/${OSGRELIEF_PLUGIN_DIR}
    INSTALL_RPATH "$ORIGIN/..")
  target_compile_options(osgdb_${name} PRIVATE ${OSGRELIEF_WARNINGS})
  install(TARGETS osgdb_${name} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/${OSGRELIEF_PLUGIN_DIR})
endfunction()

# One reader, two names: osgDB loads osgdb_<extension> for .gltf and for .glb.
osgrelief_plugin(gltf gltf/ReaderWriterGLTF.cpp)
osgrelief_plugin(glb gltf/ReaderWriterGLTF.cpp)
target_compile_definitions(osgdb_glb PRIVATE OSGRELIEF_GLB_PLUGIN)
foreach(t osgdb_gltf osgdb_glb)
  target_link_libraries(${t} PRIVATE osgRelief::OpenSceneGraph TinyGLTF::TinyGLTF)
endforeach()

osgrelief_plugin(relief relief/ReaderWriterRelief.cpp)
# It bakes on a headless context: keep libOpenGL even in programs that do not link GL.
target_link_libraries(osgdb_relief PRIVATE osgRelief::osgRelief -Wl,--no-as-needed OpenGL::OpenGL OpenGL::EGL -Wl,--as-needed)

# Loaded by osgDB for the osgRelief:: classes of .osgt/.osgb files.
osgrelief_plugin(serializers_osgrelief serializers/SerializersOsgRelief.cpp)
target_link_libraries(osgdb_serializers_osgrelief PRIVATE osgRelief::osgRelief)

# The pseudo-loader <scene>.reliefize: the scene with one ReliefLOD per object (ReliefLODBuilder).
osgrelief_plugin(reliefize reliefize/ReaderWriterReliefize.cpp)
target_link_libraries(osgdb_reliefize PRIVATE osgRelief::osgRelief -Wl,--no-as-needed OpenGL::OpenGL OpenGL::EGL -Wl,--as-needed)
