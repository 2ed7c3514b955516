# warpcheck::sweep: sweep files, ids, shards (GoogleTest), the command end to end, and the
# scale-out tests (shell: GNU parallel, kill -9 and --resume, a real single-node Slurm cluster).
warpcheck_test(test_sweep_file warpcheck::sweep test_sweep_file.cpp)
warpcheck_test(test_cli_sweep warpcheck::sweep test_cli_sweep.cpp)
