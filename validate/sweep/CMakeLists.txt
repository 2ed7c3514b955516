# warpcheck::sweep — sweep files, job expansion and ids, shards, the job runner over the
# experiment engine, and the merge into sweep.csv (docs/sweeps.md).
warpcheck_library(sweep HEADER_DIR validate/sweep
  HEADERS sweep_file.h sweep_merge.h sweep_runner.h sweep_shard.h
  SOURCES sweep_file.cpp sweep_merge.cpp sweep_runner.cpp sweep_shard.cpp
  PUBLIC warpcheck::report)
