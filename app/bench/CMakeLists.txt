# relume_bench: the benchmark's experiments (sweeps over the codec's stages, Relume against its
# peers: JPEG, x264/x265 through ffmpeg, SH/HSH/PTM fits; RD curve math; the plot rasteriser).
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
