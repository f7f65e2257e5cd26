# cppcheck on the firmware library, once per numeric variant, with the MISRA C 2012 addon
# (cppcheck's misra.py; without the rule texts it still reports the rule numbers). Fails on
# any finding that firmware_c/cppcheck/suppressions.txt does not list with its reason.
# Called by the `cppcheck_<variant>` targets (the `cppcheck` target runs the three side by side
# under `cmake --build ... -j`): cmake -DCPPCHECK=... -DSOURCE_DIR=... -DBUILD_DIR=...
# [-DVARIANTS=FLOAT] -P (VARIANTS: default all three, one after the other)
file(GLOB AP_SOURCES ${SOURCE_DIR}/src/*.c ${SOURCE_DIR}/src/control/*.c
     ${SOURCE_DIR}/generated/*.c)
if(NOT VARIANTS)
  set(VARIANTS DOUBLE FLOAT FIXED)
endif()
foreach(variant ${VARIANTS})
  set(cache ${BUILD_DIR}/${variant})
  file(MAKE_DIRECTORY ${cache})
  execute_process(
    COMMAND ${CPPCHECK} --std=c11 --enable=warning,style,performance,portability
            --inline-suppr --error-exitcode=1 --quiet --cppcheck-build-dir=${cache}
            --addon=${SOURCE_DIR}/cppcheck/misra.json
            --suppressions-list=${SOURCE_DIR}/cppcheck/suppressions.txt
            -D__GNUC__ -DAP_SCALAR_${variant} --platform=unix64
            -I${SOURCE_DIR}/src -I${SOURCE_DIR}/src/control -I${SOURCE_DIR}/generated
            ${AP_SOURCES}
    RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "cppcheck found problems in the ${variant} build")
  endif()
  message(STATUS "cppcheck ${variant}: clean")
endforeach()
