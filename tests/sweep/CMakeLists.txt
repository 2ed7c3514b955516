# warpcheck::sweep: sweep files, ids, shards (GoogleTest), the command end to end, and the
# scale-out tests (shell: GNU parallel, kill -9 and --resume, a real single-node Slurm cluster).
warpcheck_test(test_sweep_file warpcheck::sweep test_sweep_file.cpp)
warpcheck_test(test_cli_sweep warpcheck::sweep test_cli_sweep.cpp)

# Scale-out, for real (label `cluster`; each sweep is tiny: 64x48 or 160x120, 6-8 frames). The
# Slurm test starts its own single-node cluster (root, slurm-wlm and munge: setup.sh test) and
# exits 77 (skipped) when not root.
set(sweep_data ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_test(NAME sweep_parallel_shards
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/parallel_shards.sh $<TARGET_FILE:warpcheck> ${sweep_data})
add_test(NAME sweep_kill_resume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_resume.sh $<TARGET_FILE:warpcheck> ${sweep_data})
add_test(NAME sweep_slurm_cluster
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_cluster.sh $<TARGET_FILE:warpcheck> ${sweep_data}
                 ${PROJECT_SOURCE_DIR}/scripts/warpcheck-sweep-array.sbatch)
set_tests_properties(sweep_parallel_shards sweep_kill_resume sweep_slurm_cluster PROPERTIES
                     LABELS cluster TIMEOUT 600)
# Two Slurm clusters at once would fight over nothing but CPU; one sweep test at a time keeps
# the timings of the kill test's polling loop sane on 2 cores.
set_tests_properties(sweep_parallel_shards sweep_kill_resume sweep_slurm_cluster PROPERTIES
                     RESOURCE_LOCK warpcheck_sweep_cluster)
set_tests_properties(sweep_slurm_cluster PROPERTIES SKIP_RETURN_CODE 77)
