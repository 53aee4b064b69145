# Rendering on a farm (docs/farm.md): a sequence split into frame ranges must give the frames of
# one run, byte for byte. Shell tests; each writes only inside its own mktemp folder.
#   farm.render_parallel   tools/render_parallel.sh over GNU parallel (skipped without it)
#   farm.render_array      tools/slurm/render_array.sh with a stand-in sbatch: refusals, the
#                          sbatch command line, and its batch script run once per array task
#   cluster.slurm_array    a real single-node Slurm cluster (munged, slurmctld, slurmd) started
#                          and stopped by the test; skipped where Slurm cannot start (not
#                          installed, not root)
set(_run ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME farm.render_parallel
         COMMAND bash ${_run}/run_render_parallel_test.sh $<TARGET_FILE:dqpose> ${PROJECT_SOURCE_DIR})
add_test(NAME farm.render_array
         COMMAND bash ${_run}/run_render_array_script_test.sh $<TARGET_FILE:dqpose> ${PROJECT_SOURCE_DIR})
add_test(NAME cluster.slurm_array
         COMMAND bash ${_run}/run_slurm_array_test.sh $<TARGET_FILE:dqpose> ${PROJECT_SOURCE_DIR})
set_tests_properties(farm.render_parallel farm.render_array PROPERTIES LABELS farm SKIP_RETURN_CODE 77 TIMEOUT 300)
# The test stops its own daemons within its own deadlines (well under this TIMEOUT).
set_tests_properties(cluster.slurm_array PROPERTIES LABELS "cluster;farm" SKIP_RETURN_CODE 77 TIMEOUT 300)
