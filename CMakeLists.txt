cmake_minimum_required(VERSION 3.20)
project(osgRelief VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(OSGRELIEF_BUILD_TESTS "Build the GoogleTest suites" ON)
option(OSGRELIEF_BUILD_EXAMPLES "Build the example programs" ON)
option(OSGRELIEF_BUILD_BENCHMARKS "Build osgreliefbench and the Google Benchmark binary, and their tests (off: CI's sanitizer tree, which runs no benchmark)" ON)
# Sanitizers for the whole build, e.g. -DOSGRELIEF_SANITIZE=address,undefined or =thread
# (.ci/run builds a second tree with address,undefined and runs the unit and gl tests in it).
set(OSGRELIEF_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list for every target (empty: none)")
option(OSGRELIEF_FUZZ "Build the libFuzzer targets in fuzz/ (clang; implies address,undefined)" OFF)
if(OSGRELIEF_FUZZ)
  set(OSGRELIEF_SANITIZE "address,undefined")
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(OSGRELIEF_SANITIZE)
  add_compile_options(-fsanitize=${OSGRELIEF_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=${OSGRELIEF_SANITIZE})
endif()

include(GNUInstallDirs)
# The installed tree runs where it lies: programs in bin/ find libosgRelief in the library
# directory beside it, and the plugins (lib/osgPlugins-<version>/) one level up.
file(RELATIVE_PATH OSGRELIEF_BIN_TO_LIB ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set(CMAKE_INSTALL_RPATH "$ORIGIN/${OSGRELIEF_BIN_TO_LIB}")

# Every dependency comes from Debian bookworm packages (doc/design.md, Product and dependencies).
find_package(OpenSceneGraph 3.6 REQUIRED COMPONENTS osgDB osgUtil osgGA osgViewer)
find_package(OpenThreads REQUIRED)
find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
if(OSGRELIEF_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
endif()

# FindOpenSceneGraph gives variables, not targets; wrap them once so every target links the same way.
include(cmake/OpenSceneGraphTargets.cmake)
include(cmake/OpenImageIOTarget.cmake)

set(OSGRELIEF_WARNINGS -Wall -Wextra)

add_subdirectory(src/osgRelief)
add_subdirectory(osgplugin)
add_subdirectory(scenes)
if(OSGRELIEF_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(OSGRELIEF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OSGRELIEF_FUZZ)
  add_subdirectory(fuzz)
endif()

# Install and export: find_package(osgRelief) + osgRelief::osgRelief from the install tree.
include(CMakePackageConfigHelpers)
install(EXPORT osgReliefTargets
        NAMESPACE osgRelief::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/osgRelief)
configure_package_config_file(cmake/osgReliefConfig.cmake.in
        ${CMAKE_CURRENT_BINARY_DIR}/osgReliefConfig.cmake
        INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/osgRelief)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/osgReliefConfigVersion.cmake
        COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/osgReliefConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/osgReliefConfigVersion.cmake
              cmake/OpenSceneGraphTargets.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/osgRelief)
