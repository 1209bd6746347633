# Enskog theory unit tests (included by tests/CMakeLists.txt); the source is tests/unit/test_enskog.cpp.
granmix_add_unit_test(test_enskog test_enskog.cpp granmix_theory)
