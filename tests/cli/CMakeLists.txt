granmix_add_unit_test(test_cli test_cli.cpp granmix_io)
add_dependencies(test_cli granmix)
# the HDF5 C API writes the malformed files that `granmix spectrum` must refuse
target_link_libraries(test_cli PRIVATE HDF5::HDF5)
