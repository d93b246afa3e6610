set(OSGRELIEF_PUBLIC_HEADERS
    Export Version Heightfield Intersection MinMaxPyramid SafetyRadius ReliefProjection HeadlessContext ReliefAsset ReliefBaker)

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
target_link_libraries(osgRelief PUBLIC osgRelief::OpenSceneGraph glm::glm PRIVATE OpenGL::EGL OpenGL::OpenGL Threads::Threads)

install(TARGETS osgRelief EXPORT osgReliefTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${OSGRELIEF_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/osgRelief)
