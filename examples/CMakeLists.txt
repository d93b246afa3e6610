if(OSGRELIEF_BUILD_BENCHMARKS)
  add_executable(osgreliefbench osgreliefbench/osgreliefbench.cpp osgreliefbench/Report.cpp osgreliefbench/FidelityBench.cpp)
  target_link_libraries(osgreliefbench PRIVATE osgRelief::osgRelief osgReliefScenes Threads::Threads
                        -Wl,--no-as-needed OpenGL::OpenGL OpenGL::EGL -Wl,--as-needed)
  target_compile_options(osgreliefbench PRIVATE ${OSGRELIEF_WARNINGS})
  install(TARGETS osgreliefbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

add_executable(osgreliefbake osgreliefbake/osgreliefbake.cpp)
target_link_libraries(osgreliefbake PRIVATE osgRelief::osgRelief -Wl,--no-as-needed OpenGL::OpenGL OpenGL::EGL -Wl,--as-needed)
target_compile_options(osgreliefbake PRIVATE ${OSGRELIEF_WARNINGS})
install(TARGETS osgreliefbake RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The city viewer's legend is osgText (in libopenscenegraph-dev, not needed by the library).
find_library(OSGRELIEF_OSGTEXT_LIBRARY osgText REQUIRED)
add_executable(osgreliefcity osgreliefcity/osgreliefcity.cpp)
target_link_libraries(osgreliefcity PRIVATE osgRelief::osgRelief osgReliefScenes Threads::Threads
                      ${OSGRELIEF_OSGTEXT_LIBRARY}
                      -Wl,--no-as-needed OpenGL::OpenGL OpenGL::EGL -Wl,--as-needed)
target_compile_options(osgreliefcity PRIVATE ${OSGRELIEF_WARNINGS})
install(TARGETS osgreliefcity RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_executable(osgreliefize osgreliefize/osgreliefize.cpp)
target_link_libraries(osgreliefize PRIVATE osgRelief::osgRelief -Wl,--no-as-needed OpenGL::OpenGL OpenGL::EGL -Wl,--as-needed)
target_compile_options(osgreliefize PRIVATE ${OSGRELIEF_WARNINGS})
install(TARGETS osgreliefize RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
