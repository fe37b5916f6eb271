#!/usr/bin/python3
# mrcal 2.2's projection uncertainty of a calibration that camcalib solved, for
# uncertainty_test: mrcal is given camcalib's solution as its optimization inputs
# (regularization, outlier rejection and board warp off) and camcalib's pixel noise.
#
#   mrcal_uncertainty.py IN.json OUT.json
#
# IN: {"lensmodel": "LENSMODEL_OPENCV5", "intrinsics": [fx, fy, cx, cy, k1, k2, p1, p2, k3],
#      "image_size": [w, h], "spacing": s, "board_width": cols, "board_height": rows,
#      "frames_rt": [[rx, ry, rz, tx, ty, tz], ...]  (T_cam_board: rotation vector + t),
#      "observations": [[[u, v], ...rows * cols, row-major], ...one per frame],
#      "sigma": px, "queries": [{"pixel": [u, v], "distance": d or null}, ...]}
# OUT: {"rms_px": ..., "covariances": [[c00, c01, c10, c11], ...]}
import json
import sys

import numpy as np
import mrcal


def main():
    with open(sys.argv[1]) as f:
        spec = json.load(f)
    rows, cols = spec["board_height"], spec["board_width"]
    frames = np.array(spec["frames_rt"], dtype=float)
    observations = np.ones((len(frames), rows, cols, 3), dtype=float)  # weight 1
    observations[..., :2] = np.array(spec["observations"], dtype=float).reshape(
        len(frames), rows, cols, 2)
    optimization_inputs = dict(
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
    _, x, _, _ = mrcal.optimizer_callback(**optimization_inputs)
    model = mrcal.cameramodel(optimization_inputs=optimization_inputs, icam_intrinsics=0)
    covariances = []
    for query in spec["queries"]:
        q = np.array(query["pixel"], dtype=float)
        v = mrcal.unproject(q, *model.intrinsics(), normalize=True)
        distance = query["distance"]
        at_infinity = distance is None
        p_cam = v if at_infinity else v * float(distance)
        c = mrcal.projection_uncertainty(p_cam, model, atinfinity=at_infinity,
                                         what="covariance",
                                         observed_pixel_uncertainty=float(spec["sigma"]))
        covariances.append([float(c[0, 0]), float(c[0, 1]), float(c[1, 0]), float(c[1, 1])])
    with open(sys.argv[2], "w") as f:
        json.dump({"rms_px": float(np.sqrt(np.mean(x * x) * 2.0)), "covariances": covariances}, f)


if __name__ == "__main__":
    main()
