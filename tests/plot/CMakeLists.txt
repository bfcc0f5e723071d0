occloop_add_test(NAME plot_test SOURCES svg_test.cc LIBS occloop_plot TIMEOUT 60)
