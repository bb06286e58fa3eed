# The setup step of a synthetic-sequence CTest fixture (simulcap_synth_fixture):
#   cmake -DSYNTH=path/simulcap-synth -DPRESET=tiny -DSEED=3 -DOUT=dir -P SynthFixture.cmake
# Generates the sequence afresh (a folder left by an interrupted earlier run is removed
# first) and fails with the generator's messages if it fails.
foreach(var SYNTH PRESET SEED OUT)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "SynthFixture.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${OUT}" "${OUT}.partial")
get_filename_component(parent "${OUT}" DIRECTORY)
file(MAKE_DIRECTORY "${parent}")
string(TIMESTAMP start "%s")
execute_process(COMMAND "${SYNTH}" --preset "${PRESET}" --seed "${SEED}" --output "${OUT}" --quiet
                RESULT_VARIABLE rc ERROR_VARIABLE err)
string(TIMESTAMP end "%s")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "simulcap-synth --preset ${PRESET} --seed ${SEED} failed (${rc}):\n${err}")
endif()
math(EXPR seconds "${end} - ${start}")
message(STATUS "fixture: ${OUT} (preset ${PRESET}, seed ${SEED}) in ${seconds} s")
