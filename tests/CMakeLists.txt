find_package(GTest REQUIRED)
include(GoogleTest)

# Core unit suites: one executable, one file per module (tests/core/test_<module>.cpp).
file(GLOB RELUME_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp)
add_executable(relume_core_tests ${RELUME_CORE_TESTS})
# relume_bench (app/bench): test_bench.cpp covers the benchmark's pieces.
target_link_libraries(relume_core_tests PRIVATE relume_bench relume_core GTest::gtest
                      GTest::gtest_main)
# Internal stages with a pure interface are tested directly (e.g. the rate split).
# Internal headers by stage path ("codec/rd_codec.h").
target_include_directories(relume_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_compile_options(relume_core_tests PRIVATE ${RELUME_WARNINGS})
target_compile_definitions(relume_core_tests PRIVATE
    RELUME_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
set_target_properties(relume_core_tests PROPERTIES AUTOMOC OFF AUTOUIC OFF AUTORCC OFF)
gtest_discover_tests(relume_core_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Command-line contract tests (drive the relume-cli executable).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()
if(RELUME_BUILD_UI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ui/CMakeLists.txt)
  add_subdirectory(ui)
endif()

# ---- Hardening (packaging/fuzzing helper): libFuzzer targets, package and output tests ----
option(RELUME_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
if(RELUME_FUZZ)
  add_subdirectory(fuzz)
endif()
# Outputs are atomic (failed and killed runs) and encoding is deterministic, through relume-cli.
add_test(NAME outputs_atomic_deterministic
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hardening/test_outputs.sh
                 $<TARGET_FILE:relume-cli> ${CMAKE_CURRENT_BINARY_DIR}/outputs_work)
set_tests_properties(outputs_atomic_deterministic PROPERTIES TIMEOUT 300)
# The Debian package: cpack of the built tree, dpkg -x into a scratch root, run from there.
if(EXISTS ${PROJECT_SOURCE_DIR}/packaging/packaging.cmake)
  add_test(NAME package_deb
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/test_package.sh ${PROJECT_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/package_work ${CMAKE_CPACK_COMMAND}
                   ${PROJECT_VERSION})
  set_tests_properties(package_deb PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
