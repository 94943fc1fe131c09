# End-to-end tests are added here.
btf_add_tests(render_cli_tests render_cli_test.cpp LIBS btf_core)
add_dependencies(render_cli_tests btf)
