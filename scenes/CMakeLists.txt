# Scene generators shared by the tests, the benchmark and the city viewer.
add_library(osgReliefScenes STATIC ReferenceHeightfields.cpp City.cpp Objects.cpp ImageError.cpp)
target_include_directories(osgReliefScenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(osgReliefScenes PUBLIC osgRelief::osgRelief)
target_compile_options(osgReliefScenes PRIVATE ${OSGRELIEF_WARNINGS})
