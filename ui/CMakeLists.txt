# relume_ui: item models over the core's results, the panels, the OpenGL preview and the worker.
# Links relume_core (never the other way round: the core has no Qt).
file(GLOB_RECURSE RELUME_UI_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
list(FILTER RELUME_UI_SOURCES EXCLUDE REGEX "/ui/plot/")
# relume_plot: the plot renderer (QPainter, Qt6::Gui only, no widgets), shared by the studio's
# PlotWidget and the bench's PNG figures (app/bench, relume-cli bench).
add_library(relume_plot STATIC plot/plot_render.cpp plot/plot_render.h)
target_include_directories(relume_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relume_plot PUBLIC Qt6::Gui)
target_compile_options(relume_plot PRIVATE ${RELUME_WARNINGS})
set_target_properties(relume_plot PROPERTIES POSITION_INDEPENDENT_CODE ON AUTOMOC OFF AUTOUIC OFF
                                             AUTORCC OFF)

add_library(relume_ui STATIC ${RELUME_UI_SOURCES})
target_include_directories(relume_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(relume_ui PUBLIC relume_core relume_plot Qt6::Widgets Qt6::OpenGL
                                       Qt6::OpenGLWidgets)
target_compile_options(relume_ui PRIVATE ${RELUME_WARNINGS})
set_target_properties(relume_ui PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(RELUME_RESOURCE_DIR ${PROJECT_SOURCE_DIR}/resources)
qt_add_resources(relume_ui relume_resources
    PREFIX /relume
    BASE ${RELUME_RESOURCE_DIR}
    FILES
        ${RELUME_RESOURCE_DIR}/shaders/relight.vert
        ${RELUME_RESOURCE_DIR}/shaders/relight.frag
        ${RELUME_RESOURCE_DIR}/icons/relume.svg
        ${RELUME_RESOURCE_DIR}/help/getting_started.html)

install(FILES ${RELUME_RESOURCE_DIR}/relume.desktop DESTINATION share/applications)
install(FILES ${RELUME_RESOURCE_DIR}/icons/relume.svg
        DESTINATION share/icons/hicolor/scalable/apps)
