#!/usr/bin/python3
# mrcal 2.2's projection uncertainty of a calibration that camcalib solved, for
# uncertainty_test: mrcal is given camcalib's solution as its optimization inputs
# (regularization, outlier rejection and board warp off) and camcalib's pixel noise.
#
#   mrcal_uncertainty.py IN.json OUT.json
#
# IN: the problem (mrcal_problem.py) with
#      "queries": [{"pixel": [u, v], "distance": d or null}, ...]
# OUT: {"rms_px": ..., "covariances": [[c00, c01, c10, c11], ...]}
import json
import sys

import numpy as np
import mrcal

import mrcal_problem


def main():
    with open(sys.argv[1]) as f:
        spec = json.load(f)
    model, x = mrcal_problem.cameramodel(spec)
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
