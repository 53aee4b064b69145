# plot: the data tables of `dqpose plot` (positions, rotation angle and axis, angular velocity,
# errors, gaps) and their figure, drawn by gnuplot run as a subprocess (Debian's gnuplot-nox).
# Its own target so that plotting needs neither Embree nor OpenImageIO: it depends on fusion
# (logs, evaluation, interpolation) and dq only.
set(DQPOSE_PLOT_SOURCES plot_data.cpp figure.cpp gnuplot.cpp)
dqpose_check_source_list(*.cpp ${DQPOSE_PLOT_SOURCES})
list(TRANSFORM DQPOSE_PLOT_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_library(dqpose_plot STATIC ${DQPOSE_PLOT_SOURCES})
add_library(dqpose::plot ALIAS dqpose_plot)
target_link_libraries(dqpose_plot PUBLIC dqpose::fusion PRIVATE dqpose::warnings dqpose::options)
