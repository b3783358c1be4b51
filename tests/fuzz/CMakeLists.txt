# libFuzzer targets (clang). Built by the `fuzz` preset; run as described in docs/fuzzing.md.
add_executable(fuzz_mesh_load fuzz_mesh_load.cpp)
target_link_libraries(fuzz_mesh_load PRIVATE pickplan::geometry)
target_compile_options(fuzz_mesh_load PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_mesh_load PRIVATE -fsanitize=fuzzer)
