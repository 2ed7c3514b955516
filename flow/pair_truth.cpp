#include <warpcheck/flow/pair_truth.h>

#include <limits>

#include <warpcheck/flow/ground_truth.h>
#include <warpcheck/flow/object_flow.h>
#include <warpcheck/raytrace/scene/scene.h>

namespace warpcheck {

namespace {

PairObjectMotion motionBetween(const Scene& scene, double from, double to) {
  return PairObjectMotion{scene.objectWorldMotions(from, to)};
}

/// Flow from `from`'s pixels to `to` with each pixel's point moving with its object.
void flowWithObjects(const TimedFrame& from, const TimedFrame& to, const PairObjectMotion& motion,
                     FlowField& out) {
  groundTruthFlowWithObjects(from.camera->intrinsics, from.frame->depth, from.frame->object,
                             from.camera->worldFromCamera, to.camera->worldFromCamera, motion,
                             out);
}

}  // namespace

void pairTruth(const Scene& scene, const TimedFrame& base, const TimedFrame& target,
               FlowExrContent& out) {
  const PairObjectMotion forward = motionBetween(scene, base.timeS, target.timeS);
  scene.setTime(target.timeS);  // visibility of the moved points in the target's scene
  flowWithObjects(base, target, forward, out.gt);
  markOcclusions(scene, *base.camera, *target.camera, base.frame->depth, out.gt, {},
                 base.frame->object, &forward);
  out.object.assign(base.frame->object.begin(), base.frame->object.end());
  SceneFlow sceneFlow;
  sceneFlowOf(base.camera->intrinsics, base.frame->depth, base.frame->object,
              base.camera->worldFromCamera, forward, sceneFlow);
  out.sceneFlowX = std::move(sceneFlow.x);
  out.sceneFlowY = std::move(sceneFlow.y);
  out.sceneFlowZ = std::move(sceneFlow.z);

  const PairObjectMotion backward = motionBetween(scene, target.timeS, base.timeS);
  scene.setTime(base.timeS);
  flowWithObjects(target, base, backward, out.backward);
  markOcclusions(scene, *target.camera, *base.camera, target.frame->depth, out.backward, {},
                 target.frame->object, &backward);
}

void motionVectors(const Scene& scene, const TimedFrame& current, const TimedFrame& previous,
                   Frame& out) {
  FlowField flow;
  flowWithObjects(current, previous, motionBetween(scene, current.timeS, previous.timeS), flow);
  out.mvU = std::move(flow.u);
  out.mvV = std::move(flow.v);
}

void noMotionVectors(Frame& frame) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  frame.mvU.assign(frame.pixelCount(), kNaN);
  frame.mvV.assign(frame.pixelCount(), kNaN);
}

}  // namespace warpcheck
