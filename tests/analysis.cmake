# Analysis module: spectra, vortex detector, transverse relaxation rates (synthetic fields, no engine).
granmix_add_unit_test(test_analysis_spectra test_analysis_spectra.cpp granmix_analysis)
granmix_add_unit_test(test_analysis_detector test_analysis_detector.cpp granmix_analysis)
granmix_add_unit_test(test_analysis_modes test_analysis_modes.cpp granmix_analysis)
# Engine-based checks (quick one by default; *_Full with GRANMIX_FULL=1). Only when an engine library exists.
if(TARGET granmix_event)
  granmix_add_kokkos_test(test_analysis_engine test_analysis_engine.cpp granmix_analysis granmix_run)
endif()
