add_library(granmix_theory STATIC ${CMAKE_CURRENT_LIST_DIR}/enskog.cpp)
target_link_libraries(granmix_theory PUBLIC granmix_headers Eigen3::Eigen PRIVATE granmix_warnings)
