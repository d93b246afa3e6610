include(GoogleTest)

# One GoogleTest binary per area; labels: unit (CPU), gl (headless EGL), bench (reports).
# Every test finds this build's osgDB plugins through OSG_LIBRARY_PATH, as a user would.
# COST: ctest -j starts the costliest tests first; a clean clone has no timings of its own yet,
# and the long tests declared last would otherwise finish alone (CI's time counts).
function(osgrelief_test name label)
  cmake_parse_arguments(T "" "COST" "" ${ARGN})
  if(NOT T_COST)
    set(T_COST 0)
  endif()
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE osgRelief::osgRelief osgReliefScenes GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${OSGRELIEF_WARNINGS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS ${label} COST ${T_COST} ENVIRONMENT "OSG_LIBRARY_PATH=${PROJECT_BINARY_DIR}/lib")
endfunction()

osgrelief_test(test_heightfield unit test_heightfield.cpp)
osgrelief_test(test_intersection unit test_intersection.cpp)
osgrelief_test(test_safety_radius unit test_safety_radius.cpp)
osgrelief_test(test_projection unit test_projection.cpp)
osgrelief_test(test_relief_asset unit test_relief_asset.cpp)
target_link_libraries(test_relief_asset PRIVATE ZLIB::ZLIB) # builds damaged deflated files
osgrelief_test(test_gltf unit test_gltf.cpp)
osgrelief_test(test_relief_plugin unit test_relief_plugin.cpp)
osgrelief_test(test_city unit test_city.cpp)
add_dependencies(test_relief_plugin osgdb_relief)
add_dependencies(test_gltf osgdb_gltf osgdb_glb)
# The fuzzers' seed corpus is written by these tests (fuzz/, ./run.sh sanitize).
foreach(t test_relief_asset test_gltf)
  target_compile_definitions(${t} PRIVATE OSGRELIEF_CORPUS_DIR="${PROJECT_BINARY_DIR}/fuzz-corpus" OSGRELIEF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
osgrelief_test(test_headless_gl gl test_headless_gl.cpp)
osgrelief_test(test_baker gl test_baker.cpp COST 10)
osgrelief_test(test_bake_program gl test_bake_program.cpp)
osgrelief_test(test_imposter gl test_imposter.cpp)
osgrelief_test(test_image_error gl test_image_error.cpp)
osgrelief_test(test_relief_lod gl test_relief_lod.cpp)
osgrelief_test(test_relief_loading gl test_relief_loading.cpp)
osgrelief_test(test_city_bake gl test_city_bake.cpp)
osgrelief_test(test_relief_lod_builder gl test_relief_lod_builder.cpp)
osgrelief_test(test_city_program gl test_city_program.cpp)
target_compile_definitions(test_city_program PRIVATE OSGRELIEFCITY="$<TARGET_FILE:osgreliefcity>")
add_dependencies(test_city_program osgreliefcity)
target_compile_definitions(test_relief_lod_builder PRIVATE OSGRELIEFIZE="$<TARGET_FILE:osgreliefize>")
add_dependencies(test_relief_lod_builder osgreliefize osgdb_reliefize)
osgrelief_test(test_fidelity gl test_fidelity.cpp COST 10)
add_dependencies(test_relief_loading osgdb_relief osgdb_gltf osgdb_glb osgdb_serializers_osgrelief)
if(OSGRELIEF_SANITIZE MATCHES "address")
  # Stock osgconv is not instrumented: it loads our instrumented plugins with the runtime preloaded.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE OSGRELIEF_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE OSGRELIEF_LIBUBSAN OUTPUT_STRIP_TRAILING_WHITESPACE)
  target_compile_definitions(test_relief_loading PRIVATE OSGRELIEF_TOOL_PREFIX="env LD_PRELOAD=${OSGRELIEF_LIBASAN}:${OSGRELIEF_LIBUBSAN} ASAN_OPTIONS=detect_leaks=0 ")
endif()
target_link_libraries(test_image_error PRIVATE osgRelief::OpenImageIO)
target_compile_definitions(test_bake_program PRIVATE OSGRELIEFBAKE="$<TARGET_FILE:osgreliefbake>")
add_dependencies(test_bake_program osgreliefbake osgdb_gltf osgdb_glb)
# GL lookups go through the GL library the binary itself links; keep it despite --as-needed.
foreach(t test_headless_gl test_baker test_imposter test_image_error test_relief_lod test_relief_loading test_city_bake test_relief_lod_builder test_fidelity)
  target_link_libraries(${t} PRIVATE -Wl,--no-as-needed OpenGL::OpenGL OpenGL::EGL -Wl,--as-needed)
endforeach()

# A project outside this tree finds the installed package and links osgRelief::osgRelief
# (not in a sanitizer build: an uninstrumented program cannot load an instrumented library).
if(NOT OSGRELIEF_SANITIZE)
  add_test(NAME install_consumer
           COMMAND ${CMAKE_COMMAND}
                   -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install_consumer
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.cmake)
  set_tests_properties(install_consumer PROPERTIES LABELS unit TIMEOUT 300)
endif()

# The carried bundle for a GPU machine (examples/bundle.sh, ./run.sh bundle DIR): made from this
# build and run from a copy with a bare environment (not in a sanitizer build: its programs need
# the sanitizer's runtime; it carries osgreliefbench).
if(NOT OSGRELIEF_SANITIZE AND OSGRELIEF_BUILD_BENCHMARKS)
  add_test(NAME bundle_runs_alone
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle_check.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/bundle)
  set_tests_properties(bundle_runs_alone PROPERTIES LABELS gl TIMEOUT 300)
endif()

# CI's ThreadSanitizer stage sorts reports with tsan_reports.sh; it must tell the project's races
# (a real one, recorded from ReliefLOD without its lock) from OSG's.
add_test(NAME tsan_reports_classifier COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_tsan_reports.sh)
set_tests_properties(tsan_reports_classifier PROPERTIES LABELS unit)

if(OSGRELIEF_BUILD_BENCHMARKS)
# Google Benchmark: ns per ray of each method (prints figures; fails only if it cannot run).
add_executable(bench_methods bench_methods.cpp)
target_link_libraries(bench_methods PRIVATE osgRelief::osgRelief osgReliefScenes benchmark::benchmark)
target_compile_options(bench_methods PRIVATE ${OSGRELIEF_WARNINGS})
add_test(NAME bench_methods COMMAND bench_methods --benchmark_min_time=0.05)
set_tests_properties(bench_methods PROPERTIES LABELS bench TIMEOUT 300)

# Bake time of a 100k-triangle mesh (cube6, 256^2 / 512^2) on the headless context.
add_test(NAME bench_bake COMMAND osgreliefbench --bake)
set_tests_properties(bench_bake PROPERTIES LABELS bench TIMEOUT 300)

# The CPU report in its quick form: well formed, every figure finite.
add_test(NAME bench_cpu_quick
         COMMAND osgreliefbench --cpu --quick --csv ${CMAKE_CURRENT_BINARY_DIR}/bench_quick.csv
                 --precompute-csv ${CMAKE_CURRENT_BINARY_DIR}/bench_quick_precompute.csv --check)
set_tests_properties(bench_cpu_quick PROPERTIES LABELS bench TIMEOUT 300)

endif()

# The city benchmark (issue: city viewer): automatic ReliefLOD, always-mesh and always-imposter
# along the fixed path at 1280x720; frame times, triangles, image error. Fails only if it cannot
# run or a figure is not finite. Bakes are cached in the build tree.
add_test(NAME bench_city
         COMMAND osgreliefcity --bench --frames 8 --cache ${PROJECT_BINARY_DIR}/city-cache
                 --markdown ${CMAKE_CURRENT_BINARY_DIR}/bench_city.md --csv ${CMAKE_CURRENT_BINARY_DIR}/bench_city.csv
                 --out ${CMAKE_CURRENT_BINARY_DIR}/bench_city.png)
set_tests_properties(bench_city PROPERTIES LABELS bench TIMEOUT 900 RUN_SERIAL TRUE)

if(OSGRELIEF_BUILD_BENCHMARKS)
# The rendered report (Table 1 and Fig. 12) in its quick form: terrain and car, 32^2 and 64^2,
# 45 degrees; well formed, every figure finite, the plot drawn.
add_test(NAME bench_report_quick
         COMMAND osgreliefbench --report --quick --markdown ${CMAKE_CURRENT_BINARY_DIR}/bench_report_quick.md
                 --csv ${CMAKE_CURRENT_BINARY_DIR}/bench_report_quick.csv --plot ${CMAKE_CURRENT_BINARY_DIR}/bench_report_quick.png)
set_tests_properties(bench_report_quick PROPERTIES LABELS bench TIMEOUT 300 COST 30)

# cube6, box6 and auto on three of the city's archetypes: image error against the mesh, bake time.
add_test(NAME bench_layouts_quick
         COMMAND osgreliefbench --layouts --quick --markdown ${CMAKE_CURRENT_BINARY_DIR}/bench_layouts_quick.md)
set_tests_properties(bench_layouts_quick PROPERTIES LABELS bench TIMEOUT 300 COST 40)

endif()

# Memory: a paged city flown out and back six times (tiles load and expire) must not grow by
# more than 5% after its second cycle; prints resident and peak memory per cycle.
add_test(NAME city_memory_cycles
         COMMAND osgreliefcity --headless --paged --page-range 500 --max-tiles 4 --memory-cycles 6 --frames 10
                 --width 320 --height 180 --max-growth 5 --cache ${PROJECT_BINARY_DIR}/city-cache)
set_tests_properties(city_memory_cycles PROPERTIES LABELS gl TIMEOUT 600 DEPENDS bench_city)

if(OSGRELIEF_BUILD_BENCHMARKS)
# Fidelity, quick: three corpus models spread over the catalogues (./run.sh test fetches the
# corpus; without it, said, one city archetype instead), at 2x2 samples, and the mesh against
# itself exact; every figure finite.
add_test(NAME bench_fidelity_quick
         COMMAND osgreliefbench --fidelity --quick --floor --corpus ${PROJECT_BINARY_DIR}/corpus --check
                 --markdown ${CMAKE_CURRENT_BINARY_DIR}/bench_fidelity_quick.md --csv ${CMAKE_CURRENT_BINARY_DIR}/bench_fidelity_quick.csv
                 --pictures ${CMAKE_CURRENT_BINARY_DIR}/bench_fidelity_quick)
set_tests_properties(bench_fidelity_quick PROPERTIES LABELS bench TIMEOUT 600 COST 100)

# A scene of corpus furniture opened, wrapped and benchmarked by osgreliefcity (tests/town_bench.cmake).
add_test(NAME bench_town_quick
         COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:osgreliefbench> -DCITY=$<TARGET_FILE:osgreliefcity>
                 -DCORPUS=${PROJECT_BINARY_DIR}/corpus -DDIR=${CMAKE_CURRENT_BINARY_DIR}/town
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/town_bench.cmake)
set_tests_properties(bench_town_quick PROPERTIES LABELS bench TIMEOUT 600 SKIP_REGULAR_EXPRESSION "bench_town_quick: no corpus"
                     ENVIRONMENT "OSG_LIBRARY_PATH=${PROJECT_BINARY_DIR}/lib")
endif()

# The internal headers (not installed) that a test reads private state through.
target_include_directories(test_relief_lod PRIVATE ${PROJECT_SOURCE_DIR}/src/osgRelief)
# The library hides its internals; the loop's test compiles the same source.
target_include_directories(test_safety_radius PRIVATE ${PROJECT_SOURCE_DIR}/src/osgRelief)
# The octahedral encoding of the vertex normals (Quantize.h, inline) is tested with the format.
target_include_directories(test_relief_asset PRIVATE ${PROJECT_SOURCE_DIR}/src/osgRelief)
target_include_directories(test_fidelity PRIVATE ${PROJECT_SOURCE_DIR}/src/osgRelief)
target_sources(test_safety_radius PRIVATE ${PROJECT_SOURCE_DIR}/src/osgRelief/Parallel.cpp)

# The programs' command lines (examples/common/CommandLine.h): a misspelt option is refused by
# name with exit 2, a bad value with what was expected, and --help lists the options.
set(cli_programs osgreliefcity)
if(OSGRELIEF_BUILD_BENCHMARKS)
  list(APPEND cli_programs osgreliefbench)
endif()
foreach(p ${cli_programs})
  add_test(NAME cli_${p}_unknown_option COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${p}>
           -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_check.cmake)
  set_tests_properties(cli_${p}_unknown_option PROPERTIES LABELS unit)
endforeach()
