#!/usr/bin/python3
# mrcal 2.2's projection_diff of two camera models, for compare_test.
#
#   mrcal_projection_diff.py IN.json OUT.json
#
# IN: {"models": [{"lensmodel": "LENSMODEL_OPENCV5", "intrinsics": [...], "image_size": [w, h]},
#                 {...}], "gridn_width": 60, "distance": d or null}
# OUT: {"rows": Nh, "columns": Nw, "difference_px": [row-major], "Rt10": [[...] x 4]}
import json
import sys

import numpy as np
import mrcal


def main():
    with open(sys.argv[1]) as f:
        spec = json.load(f)
    models = [mrcal.cameramodel(intrinsics=(m["lensmodel"], np.array(m["intrinsics"], dtype=float)),
                                imagersize=np.array(m["image_size"], dtype=np.int32))
              for m in spec["models"]]
    # mrcal starts its fit of the implied transformation from np.random.random(6) * 1e-3:
    # seeded, so that the reference is the same on every run.
    np.random.seed(0)
    difflen, _, _, Rt10 = mrcal.projection_diff(models, gridn_width=spec["gridn_width"],
                                                distance=spec["distance"],
                                                use_uncertainties=False)
    with open(sys.argv[2], "w") as f:
        json.dump({"rows": int(difflen.shape[0]), "columns": int(difflen.shape[1]),
                   "difference_px": [float(x) for x in difflen.ravel()],
                   "Rt10": Rt10.tolist()}, f)


if __name__ == "__main__":
    main()
