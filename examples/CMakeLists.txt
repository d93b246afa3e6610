add_executable(osgreliefbench osgreliefbench/osgreliefbench.cpp)
target_link_libraries(osgreliefbench PRIVATE osgRelief::osgRelief osgReliefScenes osgRelief::OpenImageIO Threads::Threads)
target_compile_options(osgreliefbench PRIVATE ${OSGRELIEF_WARNINGS})
install(TARGETS osgreliefbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
