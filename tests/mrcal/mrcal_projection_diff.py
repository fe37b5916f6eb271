#!/usr/bin/python3
# mrcal 2.2's projection_diff of two camera models, for compare_test.
#
#   mrcal_projection_diff.py IN.json OUT.json
#
# IN: {"models": [M0, M1], "gridn_width": 60, "distances": [d or null, ...],
#      "use_uncertainties": false (default) or true}
#     each M either {"lensmodel": "LENSMODEL_OPENCV5", "intrinsics": [...], "image_size": [w, h]}
#     or a whole problem (mrcal_problem.py): a model with its optimization inputs, whose
#     uncertainty mrcal computes itself, with the problem's "sigma" as the pixel noise.
# OUT: {"runs": [one per distance: {"rows": Nh, "columns": Nw, "difference_px": [row-major],
#        "Rt10": [[...] x 4], "uncertainties_px": [[row-major] per model] (with
#        use_uncertainties)}]}
# (One run of this script for all the distances: importing mrcal takes seconds.)
import json
import sys

import numpy as np
import mrcal

import mrcal_problem


def main():
    with open(sys.argv[1]) as f:
        spec = json.load(f)
    models, sigmas = [], []
    for m in spec["models"]:
        if "frames_rt" in m:
            models.append(mrcal_problem.cameramodel(m)[0])
            sigmas.append(float(m["sigma"]))
        else:
            models.append(mrcal.cameramodel(intrinsics=(m["lensmodel"], np.array(m["intrinsics"], dtype=float)),
                                            imagersize=np.array(m["image_size"], dtype=np.int32)))
            sigmas.append(None)
    use_uncertainties = bool(spec.get("use_uncertainties", False))
    # projection_diff() calls projection_uncertainty() without a pixel noise, and mrcal then
    # takes the standard deviation of the residuals; camcalib's noise estimate divides by
    # the degrees of freedom instead. Give mrcal camcalib's sigma, as mrcal_uncertainty.py
    # does, so that the weights are the same.
    computed = {}
    original = mrcal.projection_uncertainty

    def with_our_sigma(p_cam, model, **kwargs):
        i = next(k for k, m in enumerate(models) if m is model)
        kwargs.setdefault("observed_pixel_uncertainty", sigmas[i])
        u = original(p_cam, model, **kwargs)
        computed[i] = u
        return u

    mrcal.projection_uncertainty = with_our_sigma
    runs = []
    for distance in spec["distances"]:
        computed.clear()
        # mrcal starts its fit of the implied transformation from np.random.random(6) * 1e-3:
        # seeded, so that the reference is the same on every run.
        np.random.seed(0)
        difflen, _, _, Rt10 = mrcal.projection_diff(models, gridn_width=spec["gridn_width"],
                                                    distance=distance,
                                                    use_uncertainties=use_uncertainties)
        answer = {"rows": int(difflen.shape[0]), "columns": int(difflen.shape[1]),
                  "difference_px": [float(x) for x in difflen.ravel()],
                  "Rt10": Rt10.tolist()}
        if use_uncertainties:
            if len(computed) != len(models):
                sys.exit("mrcal_projection_diff.py: mrcal did not compute the uncertainties")
            answer["uncertainties_px"] = [[float(x) if np.isfinite(x) else None
                                           for x in np.asarray(computed[i]).ravel()]
                                          for i in range(len(models))]
        runs.append(answer)
    with open(sys.argv[2], "w") as f:
        json.dump({"runs": runs}, f)


if __name__ == "__main__":
    main()
