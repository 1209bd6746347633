# Event-driven engine tests (included from tests/CMakeLists.txt). The *_Full variants run only
# with GRANMIX_FULL=1 in the environment; the default suite takes well under 3 minutes on one core
# in Release.
granmix_add_unit_test(test_event_collision ${CMAKE_CURRENT_LIST_DIR}/physics/test_event_collision.cpp granmix_run)
granmix_add_unit_test(test_event_queue ${CMAKE_CURRENT_LIST_DIR}/unit/test_event_queue.cpp granmix_event)
granmix_add_unit_test(test_event_engine ${CMAKE_CURRENT_LIST_DIR}/physics/test_event_engine.cpp granmix_run)
granmix_add_unit_test(test_event_physics ${CMAKE_CURRENT_LIST_DIR}/physics/test_event_physics.cpp granmix_run)
