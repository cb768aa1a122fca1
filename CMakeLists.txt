cmake_minimum_required(VERSION 3.25)
project(Relume VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Authoring studio for compressed image-based relighting")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RELUME_BUILD_UI "Build the Qt studio (relume)" ON)
option(RELUME_BUILD_TESTS "Build the test suites" ON)
option(RELUME_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# Warnings as errors: on in scripts/test.sh (what .ci/run runs), off for a plain build.
option(RELUME_WERROR "Treat compiler warnings as errors" OFF)

set(RELUME_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wno-deprecated-enum-enum-conversion)
# GCC 12's -Wrestrict misfires inside libstdc++'s operator+ ("." + str) at -O2 (GCC PR 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND RELUME_WARNINGS -Wno-restrict)
endif()
if(RELUME_WERROR)
  list(APPEND RELUME_WARNINGS -Werror)
endif()
if(RELUME_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
# Debian's OpenImageIO CMake config is broken (names /usr/include/opencv4): use pkg-config.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)                      # the bundle's CRC-32
find_package(nlohmann_json 3.10 REQUIRED CONFIG) # JSON (web export, relume-cli --json)

add_subdirectory(core)
if(RELUME_BUILD_UI)
  find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets OpenGL OpenGLWidgets Concurrent Test)
  qt_standard_project_setup()
  add_subdirectory(ui)
endif()
add_subdirectory(app)

if(RELUME_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(packaging/packaging.cmake OPTIONAL)
