add_library(granmix_soft STATIC ${CMAKE_CURRENT_LIST_DIR}/soft_engine.cpp)
target_link_libraries(granmix_soft PUBLIC granmix_kernels granmix_core PRIVATE granmix_warnings)
