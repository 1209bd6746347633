# Soft-sphere engine physics tests (kernel-test pattern: one executable per enabled backend).
granmix_add_kernel_test(test_soft_collision physics/test_soft_collision.cpp granmix_soft)
# Soft against event engine through the run driver (Kokkos started by the test's main).
granmix_add_kokkos_test(test_soft_vs_event physics/test_soft_vs_event.cpp granmix_run)
# On-device mode record against the host route from a snapshot (every backend).
granmix_add_kernel_test(test_soft_modes physics/test_soft_modes.cpp granmix_soft)
