# granmix_event: the event-driven hard-sphere engine (the shared initial states are in
# granmix_core, the run driver in granmix_run)
# (src/engine/run.cpp lives here for now). Included from src/CMakeLists.txt.
find_package(Threads REQUIRED)
add_library(granmix_event STATIC
  ${CMAKE_CURRENT_LIST_DIR}/event_engine.cpp
)
target_link_libraries(granmix_event PUBLIC granmix_core granmix_theory Threads::Threads PRIVATE granmix_warnings)
# The pair-time loops (scalar, SSE2, AVX-512) must give bitwise the same collision times: no
# contraction of a*b + c into an FMA, which the AVX-512 loop's target would otherwise allow.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/event_engine.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
endif()
