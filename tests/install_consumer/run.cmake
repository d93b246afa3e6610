# Installs the build tree into a scratch prefix, then configures, builds and runs a consumer.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message("${out}")
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build -DCMAKE_PREFIX_PATH=${prefix})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${CMAKE_COMMAND} -E env LD_LIBRARY_PATH=${prefix}/lib ${WORK_DIR}/build/consumer)

# The installed programs and plugins run with no LD_LIBRARY_PATH: their RUNPATH finds
# libosgRelief in the prefix.
foreach(program osgreliefbake osgreliefbench osgreliefcity osgreliefize)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=LD_LIBRARY_PATH ${prefix}/bin/${program} --help
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc MATCHES "^[0-9]+$" OR rc GREATER 2 OR "${err}" MATCHES "error while loading shared libraries")
    message(FATAL_ERROR "installed ${program} does not run (${rc}):\n${out}\n${err}")
  endif()
endforeach()
file(GLOB plugin_dirs ${prefix}/lib/osgPlugins-*)
list(LENGTH plugin_dirs n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "expected one osgPlugins directory in ${prefix}/lib, found: ${plugin_dirs}")
endif()
find_program(OSGCONV osgconv)
if(OSGCONV)
  # osgconv (OSG's, linked to nothing of ours) loads the installed plugins from the prefix.
  foreach(ext relief gltf)
    execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=LD_LIBRARY_PATH OSG_LIBRARY_PATH=${prefix}/lib OSG_NOTIFY_LEVEL=INFO
                            ${OSGCONV} --format ${ext}
                    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
    if(NOT "${out}${err}" MATCHES "ReaderWriter :" OR "${out}${err}" MATCHES "cannot open shared object")
      message(FATAL_ERROR "the installed osgdb_${ext} does not load:\n${out}\n${err}")
    endif()
  endforeach()
  # And the serializers, through a round trip of a ReliefLOD as .osgt.
  file(WRITE ${WORK_DIR}/lod.osgt "#Ascii Scene\n#Version 161\n#Generator OpenSceneGraph 3.6.5\n\nosgRelief::ReliefLOD {\n  UniqueID 1\n}\n")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=LD_LIBRARY_PATH OSG_LIBRARY_PATH=${prefix}/lib
                          ${OSGCONV} ${WORK_DIR}/lod.osgt ${WORK_DIR}/lod2.osgt
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  file(READ ${WORK_DIR}/lod2.osgt written)
  if(NOT written MATCHES "osgRelief::ReliefLOD")
    message(FATAL_ERROR "the installed serializers did not load:\n${out}\n${err}")
  endif()
endif()
message("installed programs and plugins run from ${prefix} without LD_LIBRARY_PATH")
