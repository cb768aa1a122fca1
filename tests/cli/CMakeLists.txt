add_test(NAME cli_contract
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:relume-cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(cli_contract PROPERTIES TIMEOUT 300)
add_test(NAME cli_bench_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_bench.sh $<TARGET_FILE:relume-cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/bench_work)
set_tests_properties(cli_bench_quick PROPERTIES TIMEOUT 600)
add_test(NAME cli_lights
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_lights.sh $<TARGET_FILE:relume-cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/lights_work)
set_tests_properties(cli_lights PROPERTIES TIMEOUT 120)
add_test(NAME cli_relight_modes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_relight_modes.sh $<TARGET_FILE:relume-cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/relight_modes_work)
set_tests_properties(cli_relight_modes PROPERTIES TIMEOUT 120)
add_test(NAME cli_export
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_export.sh $<TARGET_FILE:relume-cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/export_work)
set_tests_properties(cli_export PROPERTIES TIMEOUT 300)
add_test(NAME cli_eval_holdout
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_eval_holdout.sh $<TARGET_FILE:relume-cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/eval_holdout_work)
set_tests_properties(cli_eval_holdout PROPERTIES TIMEOUT 120)
add_test(NAME cli_tiled
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_tiled.sh $<TARGET_FILE:relume-cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/tiled_work)
set_tests_properties(cli_tiled PROPERTIES TIMEOUT 120)
add_test(NAME cli_args
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_args.sh $<TARGET_FILE:relume-cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/args_work)
set_tests_properties(cli_args PROPERTIES TIMEOUT 120)
