"""Ground truth against an independent numpy reprojection written here (docs/design.md §3), the
linearized flow's Jacobian against finite differences of the depth-image warp, the incremental
forms against the per-frame ones, and splatting against closed forms."""
import numpy as np
import pytest

import warpcheck
from conftest import TINY_CAMERA

# Both sides compute in double and round to float; they may differ by an ulp or two of the
# target position (|u| < 100 px: ulp 8e-6 px).
REPROJECTION_TOL_PX = 1e-4


def numpy_reprojection(depth, camera, target_from_base):
    """Exact flow and mask (no occlusion) from depth and the rigid motion, in float64."""
    intr = camera.intrinsics
    h, w = depth.shape
    us = np.arange(w) + 0.5
    vs = np.arange(h) + 0.5
    x = np.broadcast_to(((us - intr.cx) / intr.fx)[None, :], (h, w))
    y = np.broadcast_to(((vs - intr.cy) / intr.fy)[:, None], (h, w))
    z = depth.astype(np.float64)
    sky = np.isinf(z)
    rays = np.stack([x, y, np.ones_like(x)], axis=-1)
    points = np.where(sky[..., None], rays, rays * z[..., None])
    r, t = target_from_base[:3, :3], target_from_base[:3, 3]
    moved = points @ r.T + np.where(sky[..., None], 0.0, t)
    with np.errstate(divide="ignore", invalid="ignore"):
        uk = intr.fx * moved[..., 0] / moved[..., 2] + intr.cx
        vk = intr.fy * moved[..., 1] / moved[..., 2] + intr.cy
    behind = ~(moved[..., 2] > 0)
    flow = np.stack([uk - us[None, :], vk - vs[:, None]], axis=-1)
    flow[behind] = np.nan
    mask = np.zeros((h, w), np.uint8)
    mask[~((uk >= 0) & (uk < w) & (vk >= 0) & (vk < h))] = 2
    mask[behind] = 3
    mask[sky] = 4
    return flow, mask


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def moved_camera(camera, r_cam, t_cam):
    """The camera moved by (r_cam, t_cam) in its own axes: world_from_target = pose · [R t]."""
    step = np.eye(4)
    step[:3, :3], step[:3, 3] = r_cam, t_cam
    return warpcheck.Camera(camera.width, camera.height, focal_px=camera.intrinsics.fx,
                            world_from_camera=camera.world_from_camera @ step)


@pytest.fixture(scope="module")
def view(inputs, scene):
    camera = warpcheck.load_camera(str(inputs["camera"]))
    return camera, warpcheck.render(scene, camera, depth_only=True)["depth"]


MOTIONS = {
    "pure rotation": (rotation([0.2, 1, 0.1], np.radians(3)), [0, 0, 0]),
    "pure translation": (np.eye(3), [1.5, -0.5, 4.0]),
    "random rigid": (rotation(np.random.default_rng(7).normal(size=3), 0.05),
                     np.random.default_rng(8).normal(size=3) * 3),
}


@pytest.mark.parametrize("name", MOTIONS)
def test_ground_truth_equals_numpy_reprojection(view, name):
    camera, depth = view
    target = moved_camera(camera, *MOTIONS[name])
    g = warpcheck.target_from_base(camera, target)
    np.testing.assert_allclose(g, np.linalg.inv(target.world_from_camera) @ camera.world_from_camera,
                               atol=1e-9)
    flow, mask = warpcheck.ground_truth(depth, camera, target)
    expected_flow, expected_mask = numpy_reprojection(depth, camera, g)
    np.testing.assert_array_equal(mask, expected_mask)
    finite = np.isfinite(expected_flow)
    np.testing.assert_array_equal(np.isfinite(flow), finite)
    assert np.max(np.abs(flow[finite] - expected_flow[finite])) < REPROJECTION_TOL_PX
    assert np.max(np.abs(flow[finite])) > 0.5  # the motion moves pixels visibly
    if name == "pure rotation":  # no parallax: every pixel, sky included, gets a flow
        assert np.all(np.isfinite(flow))


def test_motion_is_the_point_motion(view):
    camera, _ = view
    forward = moved_camera(camera, np.eye(3), [0, 0, 2.0])  # the camera flies 2 m forward
    np.testing.assert_allclose(warpcheck.motion(camera, forward), [0, 0, -2.0, 0, 0, 0], atol=1e-12)


# Central differences of the double-precision warp: truncation error O(h²) relative to the
# second derivative, rounding ~1e-16 |x'| / h; h = 1e-6 leaves ~1e-7 relative error.
FD_STEP = 1e-6
FD_REL_TOL = 1e-6


def test_jacobian_equals_finite_differences_of_the_depth_image_warp():
    f = 300.0
    p0 = np.array([0.3, -0.2, -1.0, 0.01, -0.02, 0.015])
    for x, y, z in [(-100.5, 50.5, 20.0), (37.5, -80.5, 7.0), (120.5, 90.5, 300.0)]:
        jac = np.array(warpcheck.scale_factors(x, y, z, f, p0)).reshape(2, 6)
        for k in range(6):
            step = np.zeros(6)
            step[k] = FD_STEP
            plus = np.array(warpcheck.depth_image_warp_point(x, y, z, f, p0 + step))
            minus = np.array(warpcheck.depth_image_warp_point(x, y, z, f, p0 - step))
            fd = (plus - minus) / (2 * FD_STEP)
            np.testing.assert_allclose(jac[:, k], fd, rtol=FD_REL_TOL, atol=1e-6)


def test_dense_linearized_flow_equals_finite_differences_of_dense_warp(view):
    """The dense planes against central differences of the dense float warp: float flows
    (~1e-6 px rounding) over a step of 2e-3 give ~1e-3 px/unit of noise on derivatives of
    order f²/C ~ 50..1000, hence the relative tolerance."""
    camera, depth = view
    p0 = np.array([0.0, 0.0, -0.5, 0.002, 0.003, 0.001])
    lf = warpcheck.linearize(depth, camera, p0)
    planes = lf.parameters
    names = {(0, 0): "dx_tx", (0, 2): "dx_tz", (0, 3): "dx_wx", (0, 4): "dx_wy", (0, 5): "dx_wz",
             (1, 1): "dy_ty", (1, 2): "dy_tz", (1, 3): "dy_wx", (1, 4): "dy_wy", (1, 5): "dy_wz"}
    ground = np.isfinite(depth)
    h = 1e-3
    for (axis, k), name in names.items():
        step = np.zeros(6)
        step[k] = h
        fd = (warpcheck.depth_image_warp(depth, camera, p0 + step)[..., axis]
              - warpcheck.depth_image_warp(depth, camera, p0 - step)[..., axis]) / (2 * h)
        plane = planes[name]
        sel = ground if k < 3 else np.isfinite(plane)
        np.testing.assert_allclose(plane[sel], fd[sel], rtol=2e-3, atol=2e-2, err_msg=name)
    # At p = p0 the linearized flow is the depth-image warp itself.
    at_p0 = lf.evaluate(p0)
    di = warpcheck.depth_image_warp(depth, camera, p0)
    assert np.nanmax(np.abs(at_p0 - di)) < 1e-3


def test_incremental_forms_follow_the_per_frame_forms(view):
    camera, depth = view
    p_first = np.array([0.0, 0.0, -0.2, 0.0, 0.001, 0.0])
    dp = np.array([0.01, 0.0, -0.2, 0.0005, 0.001, 0.0005])
    di = warpcheck.IncrementalDepthImageWarp(depth, camera, p_first, dp)
    lf = warpcheck.linearize(depth, camera, p_first + 5 * dp)
    lfi = warpcheck.IncrementalLinearizedFlow(lf, p_first, dp)
    for k in range(10):
        p = p_first + k * dp
        assert di.frame == k and lfi.frame == k
        # Float accumulation bound of depth_image_warp.h / linearized_flow.h: ≲ 1e-4 px here.
        assert np.nanmax(np.abs(di.next() - warpcheck.depth_image_warp(depth, camera, p))) < 1e-4
        assert np.nanmax(np.abs(lfi.next() - lf.evaluate(p))) < 1e-4


def test_splat_moves_the_image_by_the_flow():
    h, w = 6, 8
    rgb = np.random.default_rng(1).random((h, w, 3), dtype=np.float32)
    depth = np.full((h, w), 10.0, np.float32)
    same = warpcheck.splat(rgb, np.zeros((h, w, 2), np.float32), depth)
    np.testing.assert_array_equal(same["rgb"], rgb)
    assert same["covered"].all() and same["source"][2, 3] == 2 * w + 3
    shift = np.zeros((h, w, 2), np.float32)
    shift[..., 0] = 1.0  # one pixel right
    moved = warpcheck.splat(rgb, shift, depth)
    np.testing.assert_array_equal(moved["rgb"][:, 1:], rgb[:, :-1])
    np.testing.assert_array_equal(moved["covered"][:, 0], 0)
    # Two sources on one target: the nearer wins the z-test.
    onto = np.zeros((1, 2, 2), np.float32)
    onto[0, 1, 0] = -1.0
    near = warpcheck.splat(rgb[:1, :2], onto, np.array([[5.0, 2.0]], np.float32))
    assert near["source"][0, 0] == 1 and near["covered"].tolist() == [[1, 0]]


def test_threads_do_not_change_results(view, scene):
    camera, depth = view
    target = moved_camera(camera, *MOTIONS["random rigid"])
    flow_all, mask_all = warpcheck.ground_truth(depth, camera, target, scene)
    flow_one, mask_one = warpcheck.ground_truth(depth, camera, target, scene, threads=1)
    assert np.ascontiguousarray(flow_all).tobytes() == np.ascontiguousarray(flow_one).tobytes()
    np.testing.assert_array_equal(mask_all, mask_one)
    with warpcheck.threads(1):
        frame = warpcheck.render(scene, camera)
    assert frame["rgb"].tobytes() == warpcheck.render(scene, camera, threads=2)["rgb"].tobytes()
