# granmix_analysis: Fourier spectra (exact sums + CIC/FFTW), vortex detector, transverse relaxation rates.
add_library(granmix_analysis STATIC
  ${CMAKE_CURRENT_LIST_DIR}/spectra.cpp
  ${CMAKE_CURRENT_LIST_DIR}/grid_spectrum.cpp
  ${CMAKE_CURRENT_LIST_DIR}/detector.cpp
  ${CMAKE_CURRENT_LIST_DIR}/modes.cpp)
target_link_libraries(granmix_analysis PUBLIC granmix_core granmix_theory PRIVATE PkgConfig::FFTW3 granmix_warnings)
# -fopenmp-simd: honour `#pragma omp simd` (vectorised reductions in the exact sums) without an OpenMP runtime.
target_compile_options(granmix_analysis PRIVATE $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-fopenmp-simd>)
