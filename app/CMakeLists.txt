# relume_bench: the benchmark (app/bench), outside the core.
add_subdirectory(bench)

add_executable(relume-cli cli/main.cpp cli/commands.cpp cli/args.cpp cli/report.cpp cli/bench.cpp)
target_link_libraries(relume-cli PRIVATE relume_bench relume_core)
# The bench's PNG figures need Qt6::Gui (the studio's plot renderer); without Qt they are skipped.
if(TARGET relume_bench_plot)
  target_link_libraries(relume-cli PRIVATE relume_bench_plot)
  target_compile_definitions(relume-cli PRIVATE RELUME_BENCH_PLOTS)
endif()
# Arguments parsed with CLI11, --json written with nlohmann-json (both header-only, Debian
# libcli11-dev and nlohmann-json3-dev).
find_package(CLI11 2.1 REQUIRED CONFIG)
target_link_libraries(relume-cli PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
target_sources(relume-cli PRIVATE cli/cmd_export.cpp cli/cmd_eval_holdout.cpp) # relume-cli export (web viewers, PTM)
target_sources(relume-cli PRIVATE cli/cmd_lights.cpp) # relume-cli lights (highlight RTI)
target_sources(relume-cli PRIVATE cli/cmd_relight.cpp) # relume-cli relight (and its RTI views)
target_sources(relume-cli PRIVATE cli/cmd_tiled.cpp cli/bench_large.cpp) # tiled bundles: encode --tile/--memory, --region, info
target_sources(relume-cli PRIVATE cli/bench_studio_open.cpp) # relume --bench-open: load to first relit frame
target_compile_options(relume-cli PRIVATE ${RELUME_WARNINGS})
install(TARGETS relume-cli RUNTIME DESTINATION bin)

if(RELUME_BUILD_UI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/studio/CMakeLists.txt)
  add_subdirectory(studio)
  # The studio's --bench-preview draws the bench's synthetic model (relume/bench_sweeps.h).
  if(TARGET relume)
    target_link_libraries(relume PRIVATE relume_bench)
  endif()
endif()
# The batch tool has no Qt: keep Qt's code generators (switched on project-wide) off it.
set_target_properties(relume-cli PROPERTIES AUTOMOC OFF AUTOUIC OFF AUTORCC OFF)
