# plot_tests: the data tables of `dqpose plot` against known trajectories, the gnuplot script,
# and a PNG made by gnuplot (skipped with a message when gnuplot is not installed).
dqpose_add_test_suite(plot
  SOURCES
    test_plot_data.cpp
    test_plot_figure.cpp
  LIBS dqpose::plot)
