# relume: the desktop studio (a thin main over relume_ui).
qt_add_executable(relume WIN32 MACOSX_BUNDLE main.cpp preview_bench.cpp)
target_link_libraries(relume PRIVATE relume_ui)
target_compile_options(relume PRIVATE ${RELUME_WARNINGS})
install(TARGETS relume RUNTIME DESTINATION bin BUNDLE DESTINATION .)
