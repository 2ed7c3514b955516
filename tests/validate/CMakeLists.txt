warpcheck_test(test_metrics warpcheck::validate test_metrics.cpp)
warpcheck_test(test_report warpcheck::report test_report.cpp)
warpcheck_test(test_sequence warpcheck::validate test_sequence.cpp)
warpcheck_test(test_paper_small warpcheck::report test_paper_small.cpp)
