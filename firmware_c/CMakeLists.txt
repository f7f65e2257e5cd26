# firmware_c: the autopilot's controllers in C11, one library per numeric variant.
#
# Host (default):   cmake -S firmware_c -B build/firmware/host && cmake --build ... && ctest
#   ap_<v>        static library (the firmware: src/ without host/), v = double float fixed
#   ap_<v>_shared shared library libap_<v>.so (the firmware plus src/host/ glue)
#   test_*_<v>    unit tests (ctest), ap_bench_<v> (hil bench, callgrind)
#   -DAP_SANITIZE=ON builds and tests everything under ASan + UBSan (build/firmware/sanitize)
#   target cppcheck: cppcheck (with the MISRA C 2012 addon where it runs) on every variant
#   (cppcheck_double, cppcheck_float, cppcheck_fixed: one each, side by side under -j)
# Cortex-M4: -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake (build/firmware/arm)
#   ap_float (-mfloat-abi=hard -mfpu=fpv4-sp-d16) and ap_fixed (-mfloat-abi=soft) static
#   libraries, ap_image_<v>.elf linked images, -fstack-usage / -fcallgraph-info for
#   tools/target_report.py (size and worst-case stack of ap_step); ap_pil_<v>.elf, the
#   processor-in-the-loop images (pil/: the same library on QEMU's netduinoplus2, stepped
#   over semihosting pipes by hil/pil/target.py).
cmake_minimum_required(VERSION 3.20)
project(tork_autopilot_firmware C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_C_FLAGS_RELEASE "-O2")

option(AP_SANITIZE "build and test under AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# -ffp-contract=off: no fused multiply-add, so the double build rounds as CPython does
# (hil/cbinding/build.py COMPILE_FLAGS uses the same).
set(AP_WARNINGS -Wall -Wextra -Werror -pedantic -Wshadow -Wconversion -Wdouble-promotion
    -Wstrict-prototypes -Wmissing-prototypes -Wcast-qual -Wundef)
set(AP_FLAGS -ffp-contract=off)

set(AP_LIB_SOURCES
  src/ap_fix.c src/ap_reference.c src/ap_mixer.c src/ap_autopilot.c
  src/control/ap_common.c src/control/ap_models.c src/control/ap_surge.c
  src/control/ap_roll.c src/control/ap_depth_cascaded.c src/control/ap_depth_switched.c
  src/control/ap_heading_cascaded.c src/control/ap_heading_sims.c
  generated/ap_registry.c generated/ap_defaults_table_7_2.c)
# sin, cos, tanh and fmod of the double and float builds (+ - * / only; fixed has ap_fix.c),
# and their line-of-sight waypoint guidance (the fixed build has none)
set(AP_MATH_SOURCES src/ap_math.c src/ap_guidance.c)
set(AP_INCLUDE_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/src/control
    ${CMAKE_CURRENT_SOURCE_DIR}/generated)
set(AP_VECTORS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../tests/vectors)

function(ap_variant_define variant out)
  string(TOUPPER ${variant} upper)
  set(${out} AP_SCALAR_${upper} PARENT_SCOPE)
endfunction()

# the library sources of a variant
function(ap_variant_sources variant out)
  if(variant STREQUAL "fixed")
    set(${out} ${AP_LIB_SOURCES} PARENT_SCOPE)
  else()
    set(${out} ${AP_LIB_SOURCES} ${AP_MATH_SOURCES} PARENT_SCOPE)
  endif()
endfunction()

if(CMAKE_CROSSCOMPILING)
  # --- Cortex-M4 ------------------------------------------------------------------------
  set(AP_ARM_float -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
  set(AP_ARM_fixed -mcpu=cortex-m4 -mthumb -mfloat-abi=soft)
  set(AP_ARM_LD ${CMAKE_CURRENT_SOURCE_DIR}/target/cortex_m4.ld)
  foreach(v float fixed)
    ap_variant_define(${v} def)
    ap_variant_sources(${v} srcs)
    add_library(ap_${v} STATIC ${srcs})
    target_include_directories(ap_${v} PUBLIC ${AP_INCLUDE_DIRS})
    target_compile_definitions(ap_${v} PUBLIC ${def})
    target_compile_options(ap_${v} PUBLIC ${AP_ARM_${v}} ${AP_FLAGS} ${AP_WARNINGS}
      -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su)
    add_executable(ap_image_${v} target/startup.c target/main.c)
    set_target_properties(ap_image_${v} PROPERTIES SUFFIX ".elf")
    # the start-up loops must stay loops (no memcpy/memset: the fixed image has no libc)
    target_compile_options(ap_image_${v} PRIVATE -fno-tree-loop-distribute-patterns)
    target_link_libraries(ap_image_${v} PRIVATE ap_${v})
    target_link_options(ap_image_${v} PRIVATE ${AP_ARM_${v}} -nostartfiles -T${AP_ARM_LD}
      -Wl,--gc-sections -Wl,-Map=ap_image_${v}.map)
    set_target_properties(ap_image_${v} PROPERTIES LINK_DEPENDS ${AP_ARM_LD})
    # the processor-in-the-loop image (firmware_c/pil/): the same library and start-up, a
    # main loop on semihosting pipes instead of the drivers; run by QEMU (hil/pil/target.py)
    add_executable(ap_pil_${v} target/startup.c pil/pil_main.c pil/pil_semihost.c)
    set_target_properties(ap_pil_${v} PROPERTIES SUFFIX ".elf")
    target_include_directories(ap_pil_${v} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/pil)
    target_compile_options(ap_pil_${v} PRIVATE -fno-tree-loop-distribute-patterns)
    target_link_libraries(ap_pil_${v} PRIVATE ap_${v})
    target_link_options(ap_pil_${v} PRIVATE ${AP_ARM_${v}} -nostartfiles -T${AP_ARM_LD}
      -Wl,--gc-sections -Wl,-Map=ap_pil_${v}.map)
    set_target_properties(ap_pil_${v} PROPERTIES LINK_DEPENDS ${AP_ARM_LD})
  endforeach()
  # the fixed library has no C library either: its loops stay loops (GCC would turn a zeroing
  # loop into a call of memset, which the fixed images do not have)
  target_compile_options(ap_fixed PRIVATE -fno-tree-loop-distribute-patterns)
  # the float library for size: fewer instructions per ap_step than -O2 on the Table 7.2
  # mission (1242 max against 1280) and the same bits (IEEE operations, -ffp-contract=off)
  target_compile_options(ap_float PRIVATE -Os)
  # the fixed image links without any C library or libm: only libgcc's integer helpers
  # the float image: nano libc, no libm (sin, cos, tanh and fmod are src/ap_math.c); the PIL
  # images link as their flight image
  foreach(image ap_image ap_pil)
    target_link_options(${image}_fixed PRIVATE -nostdlib)
    target_link_libraries(${image}_fixed PRIVATE gcc)
    target_link_options(${image}_float PRIVATE --specs=nano.specs --specs=nosys.specs)
  endforeach()
  return()
endif()

# --- host ---------------------------------------------------------------------------------
enable_testing()
if(AP_SANITIZE)
  set(AP_SAN -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${AP_SAN})
  add_link_options(${AP_SAN})
endif()

set(AP_TESTS common fix reference mixer surge roll depth_switched depth_cascaded heading_sims
    heading_cascaded autopilot)
foreach(v double float fixed)
  ap_variant_define(${v} def)
  ap_variant_sources(${v} srcs)
  # the library's objects are compiled once (position-independent) and go into both the
  # static library and the shared one
  add_library(ap_obj_${v} OBJECT ${srcs})
  target_include_directories(ap_obj_${v} PUBLIC ${AP_INCLUDE_DIRS})
  target_compile_definitions(ap_obj_${v} PUBLIC ${def})
  target_compile_options(ap_obj_${v} PRIVATE ${AP_WARNINGS} PUBLIC ${AP_FLAGS})
  set_target_properties(ap_obj_${v} PROPERTIES POSITION_INDEPENDENT_CODE ON)

  add_library(ap_${v} STATIC $<TARGET_OBJECTS:ap_obj_${v}>)
  target_include_directories(ap_${v} PUBLIC ${AP_INCLUDE_DIRS})
  target_compile_definitions(ap_${v} PUBLIC ${def})
  target_compile_options(ap_${v} PUBLIC ${AP_FLAGS})
  if(NOT v STREQUAL "fixed")
    target_link_libraries(ap_${v} PUBLIC m)
  endif()

  add_library(ap_hostobj_${v} OBJECT src/host/ap_host.c)
  target_include_directories(ap_hostobj_${v} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src/host)
  target_compile_options(ap_hostobj_${v} PRIVATE ${AP_WARNINGS})
  target_link_libraries(ap_hostobj_${v} PUBLIC ap_obj_${v})
  set_target_properties(ap_hostobj_${v} PROPERTIES POSITION_INDEPENDENT_CODE ON)

  add_library(ap_host_${v} STATIC $<TARGET_OBJECTS:ap_hostobj_${v}>)
  target_include_directories(ap_host_${v} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src/host)
  target_link_libraries(ap_host_${v} PUBLIC ap_${v} m)

  add_library(ap_${v}_shared SHARED $<TARGET_OBJECTS:ap_obj_${v}> $<TARGET_OBJECTS:ap_hostobj_${v}>)
  target_link_libraries(ap_${v}_shared PRIVATE m)
  set_target_properties(ap_${v}_shared PROPERTIES OUTPUT_NAME ap_${v})

  add_library(ap_testlib_${v} STATIC tests/ap_test.c)
  target_compile_options(ap_testlib_${v} PRIVATE ${AP_WARNINGS})
  target_link_libraries(ap_testlib_${v} PUBLIC ap_host_${v})
  target_include_directories(ap_testlib_${v} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)

  foreach(t ${AP_TESTS})
    add_executable(test_${t}_${v} tests/test_${t}.c)
    target_compile_options(test_${t}_${v} PRIVATE ${AP_WARNINGS})
    target_link_libraries(test_${t}_${v} PRIVATE ap_testlib_${v})
    add_test(NAME ${v}.${t} COMMAND test_${t}_${v} ${AP_VECTORS_DIR})
  endforeach()

  if(NOT v STREQUAL "fixed")  # ap_math.h: the double and float builds' sin, cos, tanh, fmod
    add_executable(test_math_${v} tests/test_math.c)
    target_compile_options(test_math_${v} PRIVATE ${AP_WARNINGS})
    target_link_libraries(test_math_${v} PRIVATE ap_testlib_${v})
    add_test(NAME ${v}.math COMMAND test_math_${v})
    if(v STREQUAL "float")  # ap_math.c again with AP_MATH_FMA and tanh's 22 (the same bits)
      target_sources(test_math_${v} PRIVATE tests/math_ref.c)
    endif()
    add_executable(test_guidance_${v} tests/test_guidance.c)
    target_compile_options(test_guidance_${v} PRIVATE ${AP_WARNINGS})
    target_link_libraries(test_guidance_${v} PRIVATE ap_testlib_${v})
    add_test(NAME ${v}.guidance COMMAND test_guidance_${v})
  endif()

  add_executable(ap_bench_${v} bench/ap_bench.c)
  target_compile_options(ap_bench_${v} PRIVATE ${AP_WARNINGS})
  target_link_libraries(ap_bench_${v} PRIVATE ap_testlib_${v})
endforeach()

# --- static analysis ----------------------------------------------------------------------
find_program(CPPCHECK cppcheck)
if(CPPCHECK)
  # one target per variant, so that `cmake --build ... --target cppcheck -j N` runs them at once
  set(AP_CPPCHECK_TARGETS)
  foreach(variant DOUBLE FLOAT FIXED)
    string(TOLOWER ${variant} v)
    add_custom_target(cppcheck_${v}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/cppcheck
      COMMAND ${CMAKE_COMMAND} -DCPPCHECK=${CPPCHECK} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
              -DBUILD_DIR=${CMAKE_BINARY_DIR}/cppcheck -DVARIANTS=${variant}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/cppcheck.cmake
      COMMENT "cppcheck (MISRA C 2012 addon) on the ${v} variant"
      VERBATIM)
    list(APPEND AP_CPPCHECK_TARGETS cppcheck_${v})
  endforeach()
  add_custom_target(cppcheck DEPENDS ${AP_CPPCHECK_TARGETS})
endif()
