# bench_town_quick: a town of corpus furniture (osgreliefbench --town-scene: 200 placements of 4
# models in rooms, nested transforms, shared and unique) opened by osgreliefcity, its objects
# wrapped and baked into a cache, and benchmarked against always-mesh. Without the corpus
# (./run.sh corpus), said and skipped. Figures printed; fails only if a step fails.
# -DBENCH=osgreliefbench -DCITY=osgreliefcity -DCORPUS=dir -DDIR=work dir
if(NOT EXISTS "${CORPUS}/manifest.tsv")
  message("bench_town_quick: no corpus in ${CORPUS} (./run.sh corpus fetches it): skipped")
  return()
endif()
file(MAKE_DIRECTORY "${DIR}")
execute_process(COMMAND "${BENCH}" --town-scene "${DIR}/town.osgb" --corpus "${CORPUS}" --town-models 4 --town-placements 200
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "osgreliefbench --town-scene failed (${rc})")
endif()
execute_process(COMMAND "${CITY}" "${DIR}/town.osgb" --bench --frames 4 --width 640 --height 360 --layout box6 --depth-res 64
                        --color-res 64 --cache "${DIR}/town-cache" --markdown "${DIR}/bench_town_quick.md" --out "${DIR}/bench_town_quick.png"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "osgreliefcity town.osgb --bench failed (${rc})")
endif()
if(NOT out MATCHES "town.osgb: 200 ReliefLODs")
  message(FATAL_ERROR "expected the town's 200 placements wrapped, each a ReliefLOD")
endif()
