# relume_core: Qt-free library. Every source of the codec, the bundle and the relighting engine.
# core/src holds one folder per stage of the pipeline (io, pca, codec, encode, bundle, relight,
# eval, util); a source left flat in core/src still builds. Internal headers are included by
# their stage path ("codec/rd_codec.h"); include/relume is the public surface (what ui/ and app/
# use).
file(GLOB_RECURSE RELUME_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(relume_core STATIC ${RELUME_CORE_SOURCES})
target_include_directories(relume_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(relume_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE PkgConfig::OIIO)
# The bundle's CRC-32 (core/src/bundle/crc32.cpp) is zlib's; web_export reads JSON with nlohmann-json.
target_link_libraries(relume_core PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
target_compile_options(relume_core PRIVATE ${RELUME_WARNINGS})
target_compile_definitions(relume_core PUBLIC RELUME_VERSION="${PROJECT_VERSION}"
                           EIGEN_DONT_PARALLELIZE)
set_target_properties(relume_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
