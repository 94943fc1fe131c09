# The consumer test (ctest `consumer_package`): installs this build into a prefix inside the
# build tree, makes a small TensorTexture with the installed btf, then configures, builds and
# runs tests/consumer against the prefix with find_package(btfkit), and once more with
# pkg-config. Arguments: -DBUILD_DIR= -DSOURCE_DIR= -DGENERATOR= -DCXX=
set(work ${BUILD_DIR}/consumer-test)
file(REMOVE_RECURSE ${work})
set(prefix ${work}/prefix)

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ok\n${out}")
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f bin/btf include/btfkit/rig/planner.h include/btfkit/core/direction.h)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install: ${prefix}/${f} missing")
  endif()
endforeach()
file(GLOB_RECURSE leaked ${prefix}/include/*_test.h ${prefix}/include/*test_support.h
     ${prefix}/include/*test_rig.h)
if(leaked)
  message(FATAL_ERROR "install: test headers installed: ${leaked}")
endif()
# Every project header an installed header includes must be installed too.
file(GLOB_RECURSE installed ${prefix}/include/btfkit/*.h)
foreach(h IN LISTS installed)
  file(STRINGS ${h} includes REGEX "^#include \"")
  foreach(line IN LISTS includes)
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" inc "${line}")
    if(NOT EXISTS ${prefix}/include/btfkit/${inc})
      message(FATAL_ERROR "install: ${h} includes ${inc}, which is not installed")
    endif()
  endforeach()
endforeach()

run("capture with the installed btf" ${prefix}/bin/btf capture --no-rig --quiet
    --sampling ${SOURCE_DIR}/tests/consumer/sampling.yaml --size 16 --spp 1 --out ${work}/data)
run("fit with the installed btf" ${prefix}/bin/btf fit --quiet ${work}/data
    --ranks 4,3 -o ${work}/model.ttex)

run("configure the consumer" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${work}/build
    -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix})
run("build the consumer" ${CMAKE_COMMAND} --build ${work}/build)
run("run the consumer" ${work}/build/consumer ${work}/model.ttex)
if(NOT last_output MATCHES "planned [0-9]+ steps")
  message(FATAL_ERROR "consumer: unexpected output: ${last_output}")
endif()

# pkg-config: the same program, compiled and linked from the .pc file's flags alone.
find_program(PKG_CONFIG pkg-config REQUIRED)
set(ENV{PKG_CONFIG_PATH} ${prefix}/lib/pkgconfig)
execute_process(COMMAND ${PKG_CONFIG} --cflags --libs btfkit RESULT_VARIABLE rc
                OUTPUT_VARIABLE flags ERROR_VARIABLE err OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config btfkit failed: ${err}")
endif()
separate_arguments(flags UNIX_COMMAND "${flags}")
# The user's own flags too (scripts/sanitize.sh: the sanitizers the libraries were built with).
separate_arguments(user_flags UNIX_COMMAND "$ENV{CXXFLAGS} $ENV{LDFLAGS}")
run("build the consumer with pkg-config" ${CXX} -O1 ${user_flags} ${SOURCE_DIR}/tests/consumer/consumer.cpp
    -o ${work}/consumer-pc ${flags})
run("run the pkg-config consumer" ${work}/consumer-pc ${work}/model.ttex)
