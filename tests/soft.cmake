# Soft-sphere engine physics tests (kernel-test pattern: one executable per enabled backend).
granmix_add_kernel_test(test_soft_collision physics/test_soft_collision.cpp granmix_soft)
