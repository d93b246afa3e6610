# Shaders from shaders/, embedded at build time (cmake/EmbedShaders.cmake).
file(GLOB OSGRELIEF_SHADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.vert ${PROJECT_SOURCE_DIR}/shaders/*.frag ${PROJECT_SOURCE_DIR}/shaders/*.geom)
set(OSGRELIEF_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedShaders.cpp)
string(REPLACE ";" "|" OSGRELIEF_SHADER_LIST "${OSGRELIEF_SHADERS}")
add_custom_command(OUTPUT ${OSGRELIEF_EMBEDDED}
    COMMAND ${CMAKE_COMMAND} "-DSHADERS=${OSGRELIEF_SHADER_LIST}" -DOUTPUT=${OSGRELIEF_EMBEDDED} -P ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
    VERBATIM
    DEPENDS ${OSGRELIEF_SHADERS} ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
    COMMENT "Embedding shaders")

set(OSGRELIEF_PUBLIC_HEADERS
    Export Version Heightfield Intersection MinMaxPyramid SafetyRadius ReliefProjection HeadlessContext ReliefAsset ReliefBaker ShaderSource ReliefImposter ReliefLOD ReliefLODBuilder FidelityMeter)

add_library(osgRelief SHARED
    Version.cpp
    Heightfield.cpp
    Intersection.cpp
    RobustSearch.cpp
    MaxMipSearch.cpp
    MinMaxPyramid.cpp
    SafetyRadius.cpp
    ReliefProjection.cpp
    Parallel.cpp
    HeadlessContext.cpp
    ReliefAsset.cpp
    ReliefBaker.cpp
    ShaderSource.cpp
    ReliefImposter.cpp
    ReliefImposterSerializer.cpp
    ReliefLOD.cpp
    ReliefLODSerializer.cpp
    ReliefLODBuilder.cpp
    FidelityMeter.cpp
    BakeScene.cpp
    ${OSGRELIEF_EMBEDDED}
    ${OSGRELIEF_PUBLIC_HEADERS})
add_library(osgRelief::osgRelief ALIAS osgRelief)

target_compile_definitions(osgRelief PRIVATE OSGRELIEF_LIBRARY OSGRELIEF_VERSION_STRING="${PROJECT_VERSION}")
target_compile_options(osgRelief PRIVATE ${OSGRELIEF_WARNINGS})
set_target_properties(osgRelief PROPERTIES
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(osgRelief PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# EGL for the headless context; libOpenGL (GLVND) so GL entry points resolve to the EGL context.
target_link_libraries(osgRelief PUBLIC osgRelief::OpenSceneGraph glm::glm PRIVATE OpenGL::EGL OpenGL::OpenGL Threads::Threads ZLIB::ZLIB)

install(TARGETS osgRelief EXPORT osgReliefTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${OSGRELIEF_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/osgRelief)
