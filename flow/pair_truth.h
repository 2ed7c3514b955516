#pragma once
/// The exact truth of one base → target pair in a scene that may move (issue "Moving
/// objects"; docs/design.md §3 "Ground truth", §5): the forward flow with visibility traced in
/// the scene at the target's time, the scene flow, and the backward flow (target → base) with
/// visibility traced at the base's time; and a frame's engine-style motion vectors.
#include <warpcheck/flow/flow_io.h>
#include <warpcheck/raytrace/render/camera.h>
#include <warpcheck/raytrace/render/frame.h>

namespace warpcheck {

class Scene;

/// A frame of a camera path as the pair needs it: its camera, its time and its render
/// (depth and object channel).
struct TimedFrame {
  const Camera* camera = nullptr;
  double timeS = 0;
  const Frame* frame = nullptr;
};

/// Fills out.gt (forward flow and mask), out.object (the base frame's), out.sceneFlow* and
/// out.backward (flow and mask at the target's pixels). Poses the scene's moving objects at the
/// target's time, then at the base's (Scene::setTime), and leaves them at the base's. On a
/// scene where nothing moves, out.gt equals groundTruthWithVisibility's bit for bit.
void pairTruth(const Scene& scene, const TimedFrame& base, const TimedFrame& target,
               FlowExrContent& out);

/// frame.mvU/mvV of `current` (its depth and object channel rendered at its time): the
/// backward flow to `previous` without visibility (what a game engine's velocity buffer holds),
/// the same values as pairTruth's backward flow of the pair (previous, current).
void motionVectors(const Scene& scene, const TimedFrame& current, const TimedFrame& previous,
                   Frame& out);

/// All NaN motion vectors (frame 0 has no previous frame).
void noMotionVectors(Frame& frame);

}  // namespace warpcheck
