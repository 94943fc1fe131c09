# Fuzz harnesses of btfkit's readers (README "Fuzzing"). Every harness builds twice:
# - in every build with tests, as fuzz_replay_<name>: the harness with a plain main() that
#   replays the seed corpus (fuzz/corpus/<name>) and every input that ever crashed or hung
#   (fuzz/regressions/<name>) as the ctest fuzz_regressions:<name>;
# - with -DBTF_FUZZ=ON (clang, scripts/fuzz.sh), as the libFuzzer binary fuzz_<name>.
set(btf_fuzz_harnesses
  rig_yaml:btf_rig
  sampling_yaml:btf_core
  schedule_yaml:btf_rig
  surface_yaml:btf_simulator
  dataset_manifest:btf_dataset
  journal:btf_dataset
  ttex:btf_fitting
  image:btf_core
  grbl_line:btf_rig)

foreach(entry IN LISTS btf_fuzz_harnesses)
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 lib)
  if(BTF_FUZZ)
    add_executable(fuzz_${name} ${name}_fuzz.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${lib})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
  if(BTF_BUILD_TESTS)
    add_executable(fuzz_replay_${name} ${name}_fuzz.cpp replay_main.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${lib})
    add_test(NAME fuzz_regressions:${name}
             COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(fuzz_regressions:${name} PROPERTIES TIMEOUT 120)
  endif()
endforeach()
