#!/usr/bin/env python3
"""Writes the plain-HDF5 fixtures of tests/recording.rs with h5py (over
libhdf5, an independent writer): recordings as users bring them, without
clonk's schema attributes. Values are exact binary fractions so that the
test compares with ==.

    pip install h5py && python3 make_h5.py

plain_root.h5: at the root, time = [0, 0.25, 0.5, 0.75, 1] (attr units="s"),
  torque = [1.5, -2.25, 0, 3, 4.125] (units="N m", variable-length string),
  speed = [600, 1200, 1800, 2400, 3000] (unit="rpm", fixed-length bytes),
  counts = int32 [1, 2, 3, 4, 5] (no unit), label = a string dataset (not
  a channel), fs = 4.0 (a scalar dataset) and a boolean root attribute
  `calibrated` (both outside what clonk's HDF5 layer reads: skipped).
plain_group.h5: in group /bench, time = [0, 2, 4, 6] (units="ms"),
  x = float32 [0.5, 1, 1.5, 2] (units="mm").
no_layout.h5: /a (2 x 3), /g/b (3,), a scalar /s, no time dataset.
bad_length.h5: time of 5 samples, x of 4.
nan_value.h5: time of 5 samples, x with NaN at index 2.
gap.h5: time = [0, 1, 2, 5, 6], x = 0..4.
bad_unit.h5: time of 3 samples, p with units="psi".
"""
import h5py
import numpy as np

T5 = [0.0, 0.25, 0.5, 0.75, 1.0]

with h5py.File("plain_root.h5", "w") as f:
    f.create_dataset("time", data=np.array(T5)).attrs["units"] = "s"
    f.create_dataset("torque", data=np.array([1.5, -2.25, 0.0, 3.0, 4.125])).attrs["units"] = "N m"
    f.create_dataset("speed", data=np.array([600.0, 1200, 1800, 2400, 3000])).attrs["unit"] = np.bytes_("rpm")
    f.create_dataset("counts", data=np.arange(1, 6, dtype="i4"))
    f.create_dataset("label", data=np.array([b"bench 3"]))
    f["fs"] = 4.0  # a scalar dataset: skipped, not a channel
    f.attrs["calibrated"] = True  # a boolean attribute: skipped

with h5py.File("plain_group.h5", "w") as f:
    g = f.create_group("bench")
    g.create_dataset("time", data=np.array([0.0, 2, 4, 6])).attrs["units"] = "ms"
    g.create_dataset("x", data=np.array([0.5, 1, 1.5, 2], dtype="f4")).attrs["units"] = "mm"

with h5py.File("no_layout.h5", "w") as f:
    f.create_dataset("a", data=np.zeros((2, 3)))
    f.create_group("g").create_dataset("b", data=np.zeros(3))
    f["s"] = 1.0

with h5py.File("bad_length.h5", "w") as f:
    f.create_dataset("time", data=np.array(T5))
    f.create_dataset("x", data=np.zeros(4))

with h5py.File("nan_value.h5", "w") as f:
    f.create_dataset("time", data=np.array(T5))
    f.create_dataset("x", data=np.array([0.0, 1.0, np.nan, 3.0, 4.0]))

with h5py.File("gap.h5", "w") as f:
    f.create_dataset("time", data=np.array([0.0, 1, 2, 5, 6]))
    f.create_dataset("x", data=np.arange(5.0))

with h5py.File("bad_unit.h5", "w") as f:
    f.create_dataset("time", data=np.array([0.0, 1, 2]))
    f.create_dataset("p", data=np.arange(3.0)).attrs["units"] = "psi"
