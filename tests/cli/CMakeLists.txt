granmix_add_unit_test(test_cli test_cli.cpp granmix_core)
add_dependencies(test_cli granmix)
