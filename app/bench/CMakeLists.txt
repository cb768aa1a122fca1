# relume_bench: the benchmark's experiments (sweeps over the codec's stages, Relume against its
# peers: JPEG, x264/x265 through ffmpeg, SH/HSH/PTM fits; RD curve math; the figures' description).
# Kept out of relume_core: the core has no popen, no ffmpeg and no plotting. Linked by relume-cli
# (`relume-cli bench`), the studio (its --bench-preview synthetic model) and the core's tests.
file(GLOB RELUME_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(relume_bench STATIC ${RELUME_BENCH_SOURCES})
target_include_directories(relume_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The stage sweeps code exactly as the encoder does: they use the core's internal decomposition
# and progress helpers (core/src), which stay private to this library.
target_include_directories(relume_bench PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_link_libraries(relume_bench PUBLIC relume_core)
target_compile_options(relume_bench PRIVATE ${RELUME_WARNINGS})
set_target_properties(relume_bench PROPERTIES POSITION_INDEPENDENT_CODE ON AUTOMOC OFF AUTOUIC OFF
                                              AUTORCC OFF)

# relume_bench_plot: the figures as PNGs, drawn by the studio's plot renderer (relume_plot,
# Qt6::Gui). Only with Qt (RELUME_BUILD_UI=ON); without it relume-cli bench writes no PNGs.
if(TARGET relume_plot)
  add_library(relume_bench_plot STATIC plot/bench_plot_render.cpp plot/bench_plot_render.h)
  target_include_directories(relume_bench_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/plot)
  target_link_libraries(relume_bench_plot PUBLIC relume_bench relume_plot)
  target_compile_options(relume_bench_plot PRIVATE ${RELUME_WARNINGS})
  set_target_properties(relume_bench_plot PROPERTIES AUTOMOC OFF AUTOUIC OFF AUTORCC OFF)
endif()
