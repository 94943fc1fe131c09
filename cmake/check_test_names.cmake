# Fails when a Catch2 test name cannot be registered with ctest as one test: ctest splits
# names at ';' (CMake's list separator), so such a test would silently never run.
# Called by the `test_names` test with -DBINARIES=<binary>|<binary>|...
string(REPLACE "|" ";" binaries "${BINARIES}")
foreach(binary IN LISTS binaries)
  execute_process(COMMAND "${binary}" --list-test-names-only
                  OUTPUT_VARIABLE names RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0 AND NOT rc GREATER 0)
    message(FATAL_ERROR "${binary}: --list-test-names-only failed (${rc})")
  endif()
  string(REPLACE ";" "<SEMICOLON>" names "${names}")
  string(REPLACE "\n" ";" lines "${names}")
  foreach(line IN LISTS lines)
    if(line MATCHES "<SEMICOLON>")
      string(REPLACE "<SEMICOLON>" ";" line "${line}")
      message(FATAL_ERROR "${binary}: test name \"${line}\" contains ';', which ctest splits")
    endif()
  endforeach()
endforeach()
message(STATUS "test names checked in ${binaries}")
