# The btfkit Python module (pybind11, for Debian's python3 with numpy), its type stub beside
# it in build/python/, and its pytest tests, one ctest per test file.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's python3 has the python3-numpy and python3-pybind11 packages; a python3 earlier
  # on PATH (pyenv, a venv) usually has neither. Cached: bench/ finds the same one.
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The python3 btfkit's module is for")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(btfkit_python NO_EXTRAS
  arrays.cpp
  dataset_binding.cpp
  errors.cpp
  image_binding.cpp
  interrupt.cpp
  model_binding.cpp
  module.cpp
  render_binding.cpp
  sampling_binding.cpp
  schedule_binding.cpp)
set_target_properties(btfkit_python PROPERTIES OUTPUT_NAME btfkit
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(btfkit_python PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(btfkit_python PRIVATE BTF_VERSION="${PROJECT_VERSION}")
target_link_libraries(btfkit_python PRIVATE btf_fitting btf_simulator btf_rig btf_dataset
                                            btf_core)
# The static libraries' symbols stay inside the module.
target_link_options(btfkit_python PRIVATE -Wl,--exclude-libs,ALL)
add_custom_command(TARGET btfkit_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/btfkit.pyi
          ${CMAKE_CURRENT_BINARY_DIR}/btfkit.pyi)

# Where `cmake --install` puts the module: the prefix's site-packages as Debian's python3
# lays it out (e.g. /usr/local/lib/python3.11/dist-packages for the default prefix).
set(BTF_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Install folder of the btfkit Python module, relative to the prefix")

if(BTF_BUILD_TESTS)
  # One ctest per test file, so that `ctest -j` spreads them over the cores. The module and
  # the btf program come from this build; temporary files go under build/test_tmp/python.
  set(btf_python_env
      PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}
      PYTHONDONTWRITEBYTECODE=1
      BTF_EXE=$<TARGET_FILE:btf>
      BTF_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      BTF_BINARY_DIR=${PROJECT_BINARY_DIR}
      BTF_PYTHON_INSTALL_DIR=${BTF_PYTHON_INSTALL_DIR}
      BTF_TEST_TMP=${PROJECT_BINARY_DIR}/test_tmp/python)
  # Seconds per test file (times BTF_TEST_TIMEOUT_SCALE).
  math(EXPR btf_python_timeout "300 * ${BTF_TEST_TIMEOUT_SCALE}")
  file(GLOB btf_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test_file IN LISTS btf_python_tests)
    get_filename_component(name ${test_file} NAME_WE)
    string(REGEX REPLACE "^test_" "" name ${name})
    add_test(NAME python:${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file})
    set_tests_properties(python:${name} PROPERTIES ENVIRONMENT "${btf_python_env}"
                         TIMEOUT ${btf_python_timeout})
  endforeach()
endif()
