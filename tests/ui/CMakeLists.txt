# QtTest suites of the studio. Model and widget suites run on the offscreen platform; the GL
# suite runs under xvfb-run (Mesa) when it is installed and skips itself when no GL context can
# be made. QSettings go to a scratch folder so that the suites never touch the user's.
set(RELUME_UI_TEST_ENV
    "QT_QPA_PLATFORM=offscreen"
    "XDG_CONFIG_HOME=${CMAKE_CURRENT_BINARY_DIR}/config"
    "XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}/runtime")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/runtime)
file(CHMOD ${CMAKE_CURRENT_BINARY_DIR}/runtime PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE)

add_library(relume_ui_test_support STATIC support/test_support.cpp)
target_include_directories(relume_ui_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relume_ui_test_support PUBLIC relume_ui Qt6::Test)

function(relume_ui_suite name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE relume_ui_test_support)
  target_compile_options(${name} PRIVATE ${RELUME_WARNINGS})
endfunction()

relume_ui_suite(test_ui_worker)
relume_ui_suite(test_ui_models)
relume_ui_suite(test_ui_widgets)
relume_ui_suite(test_ui_gl)
relume_ui_suite(test_ui_studio)
relume_ui_suite(test_ui_views)
relume_ui_suite(test_ui_views_gl)
relume_ui_suite(test_ui_sphere_import)
relume_ui_suite(test_ui_web_export)
relume_ui_suite(test_ui_input_warnings)
target_compile_definitions(test_ui_input_warnings PRIVATE
    RELUME_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
relume_ui_suite(test_ui_preview)
relume_ui_suite(test_ui_layout)
relume_ui_suite(test_ui_inputs)
relume_ui_suite(test_ui_inspect)
relume_ui_suite(test_ui_tiled)

add_test(NAME ui_worker COMMAND test_ui_worker)
add_test(NAME ui_models COMMAND test_ui_models)
add_test(NAME ui_widgets COMMAND test_ui_widgets)
add_test(NAME ui_studio COMMAND test_ui_studio)
add_test(NAME ui_views COMMAND test_ui_views)
add_test(NAME ui_preview COMMAND test_ui_preview)
add_test(NAME ui_inputs COMMAND test_ui_inputs)
add_test(NAME ui_inspect COMMAND test_ui_inspect)
set_tests_properties(ui_worker ui_models ui_widgets ui_studio ui_views ui_preview ui_inputs ui_inspect PROPERTIES
    ENVIRONMENT "${RELUME_UI_TEST_ENV}" TIMEOUT 300)
# The RTI import and export steps (issue 13): sphere lights, web export, input warnings.
add_test(NAME ui_sphere_import COMMAND test_ui_sphere_import)
add_test(NAME ui_web_export COMMAND test_ui_web_export)
add_test(NAME ui_input_warnings COMMAND test_ui_input_warnings)
set_tests_properties(ui_sphere_import ui_web_export ui_input_warnings PROPERTIES
    ENVIRONMENT "${RELUME_UI_TEST_ENV}" TIMEOUT 300)

# The shared plot renderer (relume_plot, Qt6::Gui only) and the bench's figures drawn by it.
if(TARGET relume_bench_plot)
  add_executable(test_plot_render test_plot_render.cpp)
  target_link_libraries(test_plot_render PRIVATE relume_bench_plot Qt6::Test)
  target_compile_options(test_plot_render PRIVATE ${RELUME_WARNINGS})
  add_test(NAME plot_render COMMAND test_plot_render)
  set_tests_properties(plot_render PROPERTIES ENVIRONMENT "${RELUME_UI_TEST_ENV}" TIMEOUT 120)
endif()

# relume --open sample --screenshot ... --quit, on the CPU preview.
add_test(NAME ui_app_screenshot_cpu
         COMMAND relume --open sample --screenshot ${CMAKE_CURRENT_BINARY_DIR}/shot_cpu.png
                 --quit --size 1366x768 --timeout 120)
set_tests_properties(ui_app_screenshot_cpu PROPERTIES
    ENVIRONMENT "${RELUME_UI_TEST_ENV}" TIMEOUT 180
    PASS_REGULAR_EXPRESSION "relume: screenshot .*shot_cpu.png \\(1366x768\\)")

# Asked for 1024 x 700, the window is 1024 x 700 (the docks shrink and scroll).
add_test(NAME ui_app_size_1024
         COMMAND relume --open sample --screenshot ${CMAKE_CURRENT_BINARY_DIR}/shot_1024.png
                 --quit --size 1024x700 --timeout 120)
set_tests_properties(ui_app_size_1024 PROPERTIES
    ENVIRONMENT "${RELUME_UI_TEST_ENV}" TIMEOUT 180
    PASS_REGULAR_EXPRESSION "relume: screenshot .*shot_1024.png \\(1024x700\\)"
    FAIL_REGULAR_EXPRESSION "--size 1024x700: ")

# Automation runs keep out of the user's settings; light colours say their scale.
add_test(NAME ui_settings_scope
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/settings_scope.sh $<TARGET_FILE:relume>
                 $<TARGET_FILE:relume-cli>)
set_tests_properties(ui_settings_scope PROPERTIES TIMEOUT 240)

find_program(RELUME_XVFB_RUN xvfb-run)
set(RELUME_GL_ENV
    "XDG_CONFIG_HOME=${CMAKE_CURRENT_BINARY_DIR}/config"
    "XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}/runtime"
    "LIBGL_ALWAYS_SOFTWARE=1"
    # Mesa draws in software here: the studio would pick the CPU preview (gl_probe.h).
    "RELUME_PREVIEW=gl")
if(RELUME_XVFB_RUN)
  set(RELUME_GL_WRAP ${RELUME_XVFB_RUN} -a -s "-screen 0 1920x1200x24")
  add_test(NAME ui_gl COMMAND ${RELUME_GL_WRAP} $<TARGET_FILE:test_ui_gl>)
  add_test(NAME ui_views_gl COMMAND ${RELUME_GL_WRAP} $<TARGET_FILE:test_ui_views_gl>)
  # A tiled bundle: overview at once, tiles on zoom (GL and CPU previews); screenshots tiled_*.png.
  add_test(NAME ui_tiled COMMAND ${RELUME_GL_WRAP} $<TARGET_FILE:test_ui_tiled>)
  # The window at 1366x768, 1440x900 and 1920x1080; screenshots layout_*.png in the build folder.
  add_test(NAME ui_layout COMMAND ${RELUME_GL_WRAP} $<TARGET_FILE:test_ui_layout>)
  add_test(NAME ui_app_screenshot_gl
           COMMAND ${RELUME_GL_WRAP} $<TARGET_FILE:relume> --open sample
                   --screenshot ${CMAKE_CURRENT_BINARY_DIR}/shot_gl.png --quit --size 1366x768
                   --timeout 120)
  set_tests_properties(ui_app_screenshot_gl PROPERTIES
      ENVIRONMENT "${RELUME_GL_ENV}" TIMEOUT 180
      PASS_REGULAR_EXPRESSION "preview OpenGL")
  # Left to choose, the studio shows the CPU engine's preview on a software renderer.
  add_test(NAME ui_app_software_gl_picks_cpu
           COMMAND ${RELUME_GL_WRAP} $<TARGET_FILE:relume> --open sample
                   --screenshot ${CMAKE_CURRENT_BINARY_DIR}/shot_auto.png --quit --size 1366x768
                   --timeout 120)
  set_tests_properties(ui_app_software_gl_picks_cpu PROPERTIES
      ENVIRONMENT "XDG_CONFIG_HOME=${CMAKE_CURRENT_BINARY_DIR}/config;XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}/runtime;LIBGL_ALWAYS_SOFTWARE=1"
      TIMEOUT 180 PASS_REGULAR_EXPRESSION "preview CPU")
else()
  # Without Xvfb the suite starts on offscreen and skips itself with a message.
  add_test(NAME ui_gl COMMAND test_ui_gl)
  add_test(NAME ui_views_gl COMMAND test_ui_views_gl)
  add_test(NAME ui_tiled COMMAND test_ui_tiled)
  add_test(NAME ui_layout COMMAND test_ui_layout)
  list(APPEND RELUME_GL_ENV "QT_QPA_PLATFORM=offscreen")
endif()
set_tests_properties(ui_gl ui_views_gl ui_layout ui_tiled PROPERTIES ENVIRONMENT "${RELUME_GL_ENV}" TIMEOUT 300)
set_tests_properties(ui_layout ui_tiled PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# The same on the offscreen platform: no OpenGL, the CPU preview only.
add_test(NAME ui_tiled_cpu COMMAND test_ui_tiled)
set_tests_properties(ui_tiled_cpu PROPERTIES ENVIRONMENT "${RELUME_UI_TEST_ENV}" TIMEOUT 300
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cpu)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cpu)
