"""Makes a recording for the rig diagnosis benchmark from a clonk run.h5:
the chosen sensor channels with 2 % white noise (of each channel's
standard deviation, fixed seed) as CSV with a `time` column."""
import sys

import h5py
import numpy as np

src, out, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
channels = sys.argv[4].split(",")
with h5py.File(src, "r") as f:
    t = f["run/time"][:]
    rng = np.random.default_rng(seed)
    cols = [t]
    for c in channels:
        x = f["run/sensors/" + c][:]
        cols.append(x + 0.02 * np.std(x) * rng.standard_normal(len(x)))
np.savetxt(out, np.column_stack(cols), delimiter=",", header=",".join(["time"] + channels), comments="")
