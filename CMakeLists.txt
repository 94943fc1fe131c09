cmake_minimum_required(VERSION 3.20)
project(btfkit VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BTF_NATIVE "Optimise for this machine's CPU (-march=native); for benchmarks only" OFF)
option(BTF_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(BTF_BUILD_BENCH "Build the benchmarks" ON)
option(BTF_WERROR "Treat compiler warnings as errors (CI sets it)" OFF)
option(BTF_BUILD_PYTHON "Build the btfkit Python module (python/, pybind11)" ON)
option(BTF_FUZZ "Build the libFuzzer harnesses (clang; scripts/fuzz.sh sets it)" OFF)
# Multiplies the time limits of the tests that have one; scripts/sanitize.sh raises it (an
# instrumented build on a loaded machine is several times slower).
set(BTF_TEST_TIMEOUT_SCALE 1 CACHE STRING "Factor on the tests' time limits")

# Static libraries, position-independent so that a shared module (Python) can link them.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(BTF_NATIVE)
  add_compile_options(-march=native)
endif()

# The warnings btfkit's own code meets, linked privately into every target built here
# (never exported: a consumer chooses its own).
add_library(btf_warnings INTERFACE)
target_compile_options(btf_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Woverloaded-virtual
  -Wcast-qual -Wformat=2 -Wimplicit-fallthrough -Wmissing-declarations -Wno-unused-parameter
  $<$<BOOL:${BTF_WERROR}>:-Werror>)

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(btfkit_serialport REQUIRED IMPORTED_TARGET libserialport)
# Debian 12's OpenImageIOConfig.cmake lists /usr/include/opencv4 (absent without OpenCV)
# as an include directory, which CMake rejects; its pkg-config file is clean.
pkg_check_modules(btfkit_oiio REQUIRED IMPORTED_TARGET OpenImageIO)

if(BTF_BUILD_TESTS)
  enable_testing()
  set(BTF_TEST_TMPDIR ${PROJECT_BINARY_DIR}/test_tmp/tmp)
  file(MAKE_DIRECTORY ${BTF_TEST_TMPDIR})
  find_package(Catch2 2 REQUIRED)
  include(Catch)
  add_library(btf_catch_main STATIC tests/catch_main.cpp)
  target_link_libraries(btf_catch_main PUBLIC Catch2::Catch2)
endif()

# btf_add_tests(<name> <sources...> LIBS <libs...>): one Catch2 binary per library,
# each test case registered with ctest so `ctest -j` spreads them over the cores.
function(btf_add_tests name)
  if(NOT BTF_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE btf_catch_main ${T_LIBS})
  target_compile_definitions(${name} PRIVATE BTF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             BTF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # TMPDIR in the build tree: the temporary files of two builds' suites run at once (or of a
  # developer's and a sanitizer build) never collide.
  math(EXPR timeout "300 * ${BTF_TEST_TIMEOUT_SCALE}")
  catch_discover_tests(${name} TEST_PREFIX "${name}:"
                       PROPERTIES TIMEOUT ${timeout} ENVIRONMENT "TMPDIR=${BTF_TEST_TMPDIR}")
  set_property(GLOBAL APPEND PROPERTY BTF_TEST_BINARIES "$<TARGET_FILE:${name}>")
endfunction()

add_subdirectory(core)
add_subdirectory(rig)
add_subdirectory(simulator)
add_subdirectory(dataset)
add_subdirectory(acquisition)
add_subdirectory(fitting)
add_subdirectory(pipeline)
add_subdirectory(cli)
add_subdirectory(fuzz)
if(BTF_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(BTF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
include(cmake/install.cmake)

# Every target defined in the project's folders gets the warnings.
function(btf_link_warnings dir)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(NOT type STREQUAL "INTERFACE_LIBRARY" AND NOT type STREQUAL "UTILITY")
      target_link_libraries(${t} PRIVATE $<BUILD_INTERFACE:btf_warnings>)
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    btf_link_warnings(${sub})
  endforeach()
endfunction()

if(BTF_BUILD_TESTS)
  add_subdirectory(tests)
  # Every Catch2 test name must reach ctest whole (see cmake/check_test_names.cmake).
  get_property(btf_test_binaries GLOBAL PROPERTY BTF_TEST_BINARIES)
  list(JOIN btf_test_binaries "|" btf_test_binaries)
  # The sources as .clang-format lays them out (cmake/check_format.cmake).
  # scripts/install-deps.sh installs clang-format; without it the check cannot run.
  find_program(BTF_CLANG_FORMAT NAMES clang-format clang-format-14)
  if(BTF_CLANG_FORMAT)
    add_test(NAME format COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                                 -DCLANG_FORMAT=${BTF_CLANG_FORMAT}
                                 -P ${PROJECT_SOURCE_DIR}/cmake/check_format.cmake)
  else()
    message(WARNING "clang-format not found: the format test is left out")
  endif()
  add_test(NAME test_names COMMAND ${CMAKE_COMMAND} "-DBINARIES=${btf_test_binaries}" -P
                                   ${PROJECT_SOURCE_DIR}/cmake/check_test_names.cmake)
endif()
btf_link_warnings(${PROJECT_SOURCE_DIR})
