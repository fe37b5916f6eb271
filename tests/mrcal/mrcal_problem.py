# camcalib's solution of a chessboard problem as mrcal 2.2's optimization inputs
# (regularization, outlier rejection and board warp off), for the scripts of this folder.
#
# The problem (tests/support/mrcal.h, mrcal_problem()):
#   {"lensmodel": "LENSMODEL_OPENCV5", "intrinsics": [fx, fy, cx, cy, k1, k2, p1, p2, k3],
#    "image_size": [w, h], "spacing": s, "board_width": cols, "board_height": rows,
#    "frames_rt": [[rx, ry, rz, tx, ty, tz], ...]  (T_cam_board: rotation vector + t),
#    "observations": [[[u, v], ...rows * cols, row-major], ...one per frame],
#    "sigma": camcalib's pixel noise (px)}
import numpy as np
import mrcal


def optimization_inputs(spec):
    rows, cols = spec["board_height"], spec["board_width"]
    frames = np.array(spec["frames_rt"], dtype=float)
    observations = np.ones((len(frames), rows, cols, 3), dtype=float)  # weight 1
    observations[..., :2] = np.array(spec["observations"], dtype=float).reshape(
        len(frames), rows, cols, 2)
    return dict(
        lensmodel=spec["lensmodel"],
        intrinsics=np.array([spec["intrinsics"]], dtype=float),
        extrinsics_rt_fromref=np.zeros((0, 6), dtype=float),
        frames_rt_toref=frames,
        points=None,
        observations_board=observations,
        indices_frame_camintrinsics_camextrinsics=np.array(
            [[i, 0, -1] for i in range(len(frames))], dtype=np.int32),
        observations_point=None,
        indices_point_camintrinsics_camextrinsics=None,
        calobject_warp=None,
        imagersizes=np.array([spec["image_size"]], dtype=np.int32),
        calibration_object_spacing=float(spec["spacing"]),
        verbose=False,
        do_optimize_intrinsics_core=True,
        do_optimize_intrinsics_distortions=True,
        do_optimize_extrinsics=True,
        do_optimize_frames=True,
        do_optimize_calobject_warp=False,
        do_apply_regularization=False,
        do_apply_outlier_rejection=False,
    )


def cameramodel(spec):
    """The cameramodel with its optimization inputs, and mrcal's residuals there."""
    inputs = optimization_inputs(spec)
    _, x, _, _ = mrcal.optimizer_callback(**inputs)
    return mrcal.cameramodel(optimization_inputs=inputs, icam_intrinsics=0), x
