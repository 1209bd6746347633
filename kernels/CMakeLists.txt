# granmix_kernels: the only code that launches Kokkos work. Kernels are templates on the
# execution space (header files here), instantiated by the engines and by the kernel tests;
# runtime.cpp wraps Kokkos initialisation for the CLI.
add_library(granmix_kernels STATIC runtime.cpp)
target_include_directories(granmix_kernels PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(granmix_kernels PUBLIC granmix_core Kokkos::kokkos PRIVATE granmix_warnings)
