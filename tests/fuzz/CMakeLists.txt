# libFuzzer harnesses of the file loaders (JSON reader, scene, sand.json, curve CSV, STDB).
# Built only in a clang build configured with -DGRAINFIT_FUZZ=ON (scripts/fuzz.sh makes one in
# build-fuzz/, with -DGRAINFIT_SANITIZE=ON so ASan and UBSan watch every input); a no-op otherwise.
if(NOT GRAINFIT_FUZZ)
  return()
endif()

add_custom_target(fuzz)
function(grainfit_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE GRAINFIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(fuzz ${name})
endfunction()

grainfit_add_fuzzer(fuzz_json_reader grainfit::scene)
grainfit_add_fuzzer(fuzz_scene grainfit::scene)
grainfit_add_fuzzer(fuzz_sand_config grainfit::calibrate)
grainfit_add_fuzzer(fuzz_curve_csv grainfit::calibrate)
grainfit_add_fuzzer(fuzz_stdb grainfit::calibrate)
