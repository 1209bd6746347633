# Analysis module: spectra, vortex detector, transverse relaxation rates (synthetic fields, no engine).
granmix_add_unit_test(test_analysis_spectra test_analysis_spectra.cpp granmix_analysis)
granmix_add_unit_test(test_analysis_detector test_analysis_detector.cpp granmix_analysis)
granmix_add_unit_test(test_analysis_modes test_analysis_modes.cpp granmix_analysis)
# Engine-based checks (quick one by default; *_Full with GRANMIX_FULL=1). Only when an engine library exists.
if(TARGET granmix_event)
  granmix_add_kokkos_test(test_analysis_engine test_analysis_engine.cpp granmix_analysis granmix_run)
endif()
# The bracket script (scripts/bracket.sh, README "Vortex detector"): two box sizes, two replicates
# each, 100 cpp, so the script never rots. 0.6 L_vortex stays stable; at 1.6 L_vortex ln E of shell
# 1 grows at 0.073 per cpp (methods.md §2), the level 20 is crossed within ~60 cpp of the transient.
if(TARGET granmix_event)
  # the script's exit status and its table rows both count (grep -q fails the test without them)
  add_test(NAME analysis.bracket_script.quick
           COMMAND bash -c "out=$(bash ${PROJECT_SOURCE_DIR}/scripts/bracket.sh ${PROJECT_SOURCE_DIR}/scenes/default.toml 100 2 '0.6 1.6' ${PROJECT_BINARY_DIR}/bracket_quick -- --threads 1) && echo \"$out\" && echo \"$out\" | grep -q '^| 0.6 | 96 | 2 | 0 / 2 |' && echo \"$out\" | grep -q '^| 1.6 | 1825 | 2 | 2 / 2 |'")
  set_tests_properties(analysis.bracket_script.quick PROPERTIES TIMEOUT 300
                       ENVIRONMENT GRANMIX_BUILD=${PROJECT_BINARY_DIR})
endif()
