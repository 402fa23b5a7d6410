# Fuzz targets (issue 18): one LLVMFuzzerTestOneInput per reader a user or a peer can feed.
#
# With -DDEMSVC_FUZZ=ON (clang-14; tests/fuzz/run.sh configures build-fuzz so) each is a
# libFuzzer binary, everything instrumented with AddressSanitizer and UBSan. In the ordinary
# build each is a replay binary (replay_main.cc) that ctest runs over the seed corpus and the
# inputs that once crashed it (tests/fuzz/corpus/<target>, tests/fuzz/regressions/<target>).
set(DEM_FUZZ_TARGETS
    "fuzz_case:dem_scenario"
    "fuzz_scene:dem_scene"
    "fuzz_stl:dem_engine"
    "fuzz_checkpoint:dem_scene"
    "fuzz_resume:dem_scene"
    "fuzz_request:dem_server"
    "fuzz_artifact:dem_server"
    "fuzz_upload:dem_server")
set(DEM_FUZZ_NAMES "")
foreach(entry ${DEM_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 lib)
  list(APPEND DEM_FUZZ_NAMES ${name})
  if(DEMSVC_FUZZ)
    add_executable(${name} ${name}.cc)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name} ${name}.cc replay_main.cc)
    add_test(NAME fuzz.${name}.replay
             COMMAND ${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(fuzz.${name}.replay PROPERTIES TIMEOUT 300)
  endif()
  target_link_libraries(${name} PRIVATE ${lib})
  target_compile_options(${name} PRIVATE -Wno-restrict)
endforeach()
add_custom_target(fuzz_targets DEPENDS ${DEM_FUZZ_NAMES})
