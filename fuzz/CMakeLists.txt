# libFuzzer targets (OSGRELIEF_FUZZ=ON, with clang): the .relief reader and the glTF reader.
# The library and these targets are built with -fsanitize=fuzzer-no-link,address,undefined.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "OSGRELIEF_FUZZ needs clang (CXX=clang++): libFuzzer comes with it")
endif()
add_executable(fuzz_relief fuzz_relief.cpp)
target_link_libraries(fuzz_relief PRIVATE osgRelief::osgRelief)
add_executable(fuzz_gltf fuzz_gltf.cpp)
target_link_libraries(fuzz_gltf PRIVATE osgRelief::OpenSceneGraph TinyGLTF::TinyGLTF)
foreach(t fuzz_relief fuzz_gltf)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
