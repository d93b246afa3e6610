# Runs PROGRAM with a misspelt option, a bad value and --help; fails unless each is answered as
# CommandLine.h promises.
execute_process(COMMAND ${PROGRAM} --threshhold 3 RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "unknown option '--threshhold'")
  message(FATAL_ERROR "a misspelt option: exit ${rc}, said:\n${out}${err}")
endif()
execute_process(COMMAND ${PROGRAM} --supersample 99 RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--supersample expects an integer in \\[1, [48]\\], got '99'")
  message(FATAL_ERROR "a bad value: exit ${rc}, said:\n${out}${err}")
endif()
execute_process(COMMAND ${PROGRAM} --help RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "Usage: " OR NOT out MATCHES "--supersample <[NS]>")
  message(FATAL_ERROR "--help: exit ${rc}, said:\n${out}${err}")
endif()
