#!/usr/bin/python3
"""Reading the calibration spancald committed (docs/output-format.md): one revision, checked
with its manifest, each camera's .cameramodel loaded with mrcal (Debian: python3-mrcal).

    /usr/bin/python3 read_revision.py /var/lib/spancald/extrinsics

Exit status 0: every file verified and loaded; 1: anything else (the message says what).
"""
import hashlib
import os
import sys

import mrcal
import numpy as np


def main(directory):
    # 1. Resolve `current` once: a commit meanwhile replaces the link, never this folder.
    if not os.path.exists(os.path.join(directory, "current")):
        raise RuntimeError(f"{directory}/current: nothing committed yet")
    rev = os.path.realpath(os.path.join(directory, "current"))
    # 2. Integrity: every file against SHA256SUMS (what `sha256sum -c SHA256SUMS` checks).
    models = []
    with open(os.path.join(rev, "SHA256SUMS")) as manifest:
        for line in manifest:
            digest, name = line[:64], line[66:].rstrip("\n")
            with open(os.path.join(rev, name), "rb") as f:
                if hashlib.sha256(f.read()).hexdigest() != digest:
                    raise RuntimeError(f"{rev}/{name}: damaged (SHA-256 differs)")
            if name.endswith(".cameramodel"):
                models.append(name)
    print(f"revision {rev} verified")
    # 3. Each camera alone: intrinsics (fx fy cx cy k1 k2 p1 p2 k3) and rt_cam_ref (the
    #    transform from the base frame into the camera; translation in mm).
    for name in models:
        m = mrcal.cameramodel(os.path.join(rev, name))
        lens, intr = m.intrinsics()
        rt = m.extrinsics_rt_fromref()
        T_base_cam = mrcal.invert_Rt(mrcal.Rt_from_rt(rt))  # 4x3: R then t
        print(f"{name} ({lens}): fx {intr[0]:.17g} fy {intr[1]:.17g} cx {intr[2]:.17g} "
              f"cy {intr[3]:.17g} k1 {intr[4]:.17g} t {' '.join('%.17g' % x for x in T_base_cam[3])} mm")
        # e.g. where the camera sees a point 2 m in front of it:
        assert np.all(np.isfinite(mrcal.project(np.array([0.0, 0.0, 2000.0]), lens, intr)))


if __name__ == "__main__":
    try:
        main(sys.argv[1] if len(sys.argv) > 1 else "/var/lib/spancald/extrinsics")
    except Exception as e:  # noqa: BLE001 - the example's one message
        print(f"read_revision.py: {e}", file=sys.stderr)
        sys.exit(1)
