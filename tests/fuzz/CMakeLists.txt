# libFuzzer targets (RELUME_FUZZ=ON, clang only). Build them in their own build folder:
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DRELUME_FUZZ=ON \
#         -DRELUME_BUILD_UI=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo
#   cmake --build build-fuzz --target relume_fuzzers
#   tests/fuzz/run_fuzzers.sh build-fuzz 120      # every target for 120 s on its seeds
# The core is compiled a second time, instrumented for coverage and with AddressSanitizer and
# UndefinedBehaviorSanitizer; relume_core itself and everything else in the build stay as they are.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RELUME_FUZZ needs clang: configure a separate build folder with "
                      "-DCMAKE_CXX_COMPILER=clang++")
endif()

set(RELUME_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
file(GLOB_RECURSE RELUME_FUZZ_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/core/src/*.cpp)
add_library(relume_core_fuzz STATIC ${RELUME_FUZZ_CORE_SOURCES})
# core/src is public here: the fuzz targets drive internal coders ("codec/plane_codec.h").
target_include_directories(relume_core_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/core/include
                           ${PROJECT_SOURCE_DIR}/core/src)
target_link_libraries(relume_core_fuzz PUBLIC Eigen3::Eigen Threads::Threads PkgConfig::OIIO ZLIB::ZLIB
                                              nlohmann_json::nlohmann_json)
target_compile_definitions(relume_core_fuzz PUBLIC RELUME_VERSION="${PROJECT_VERSION}"
                           EIGEN_DONT_PARALLELIZE)
target_compile_options(relume_core_fuzz PRIVATE ${RELUME_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)

set(RELUME_FUZZERS fuzz_bundle fuzz_plane fuzz_coefficients fuzz_light_file)
foreach(name IN LISTS RELUME_FUZZERS)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE relume_core_fuzz)
  target_compile_options(${name} PRIVATE ${RELUME_FUZZ_FLAGS} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

# Seed corpora made with the current encoder (so they follow the bundle format as it is):
# bundles for fuzz_bundle, and the coded planes and coefficient tables cut out of them. The .lp
# seeds are committed (tests/fuzz/corpus/light_file).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE relume_core_fuzz)
target_compile_options(fuzz_make_seeds PRIVATE ${RELUME_FUZZ_FLAGS})
target_link_options(fuzz_make_seeds PRIVATE -fsanitize=address,undefined)
set(RELUME_FUZZ_SEED_STAMP ${CMAKE_CURRENT_BINARY_DIR}/seeds/.stamp)
add_custom_command(OUTPUT ${RELUME_FUZZ_SEED_STAMP}
                   COMMAND fuzz_make_seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds
                   COMMAND ${CMAKE_COMMAND} -E touch ${RELUME_FUZZ_SEED_STAMP}
                   DEPENDS fuzz_make_seeds VERBATIM)
add_custom_target(relume_fuzzers ALL DEPENDS ${RELUME_FUZZERS} ${RELUME_FUZZ_SEED_STAMP})
