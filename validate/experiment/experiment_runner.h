#pragma once
/// Runs a whole experiment (every sequence of an experiment file) and writes its results:
/// the library side of `warpcheck run` and `warpcheck paper`.
#include <warpcheck/validate/experiment/experiment.h>
#include <warpcheck/validate/experiment/run_metadata.h>
#include <warpcheck/validate/experiment/sequence.h>

#include <functional>
#include <string>
#include <vector>

namespace warpcheck {

struct ExperimentOutcome {
  std::vector<SequenceResult> sequences;
  RunMetadata metadata;
  PhaseProfile profile;  ///< wall time per phase of the run (`--profile`)
};

/// Progress of a whole experiment: the running sequence's label ("<experiment> [<sequence>]"),
/// frames done and frames in all sequences. The engine only reports; a front-end draws.
using ExperimentProgress =
    std::function<void(const std::string& label, long long done, long long total)>;

/// Validates every input (scene, every path) before any work, then runs each sequence.
/// `onProgress`, when set, is called after every frame and once more at the end.
ExperimentOutcome runExperiment(const ExperimentConfig& config, const std::string& command,
                                const ExperimentProgress& onProgress = {});

}  // namespace warpcheck
