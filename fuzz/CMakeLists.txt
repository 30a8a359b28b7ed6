# libFuzzer targets (clang only): configure with the `fuzz` preset.
foreach(name fuzz_scene fuzz_cli)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE granular_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_scene PRIVATE granular::compare)
target_link_libraries(fuzz_cli PRIVATE granular_cli)
