#!/usr/bin/env python3
"""Writes the UFF 58b (binary) fixtures of tests/recording.rs with pyuff
2.5.8 (PyPI), an independent writer, together with the ASCII dataset 58 of
the same data, so that the binary reader is tested for exact equality with
the ASCII one.

    pip install pyuff==2.5.8 && python3 make_uff58b.py

Values are dyadic fractions with at most 12 significant digits, so that the
ASCII file (%20.11e) holds them exactly and both files must read to the
same f64s. 8 samples, x0 = 0.25 s, dx = 0.125 s (exact in %13.5e).

binary_mixed.uff: three datasets, binary, ASCII, binary (pyuff writes
  the binary ones little-endian IEEE doubles, record 12 onwards):
  torque = [1.5, -2.25, 0.125, 3, 4.125, -0.0625, 1024.5, 7] N m   (binary)
  speed  = 100 + 2.5 i, i < 8                     rpm   (ASCII)
  accel  = (-1)^i (i + 0.5) / 4                   m/s^2 (binary)
ascii_same.uff: the same three datasets, all ASCII.
complex_binary.uff / complex_ascii.uff: one complex, evenly spaced time
  history z = (i + 0.5) - 0.25 i j, i < 8, unit V, binary and ASCII.
"""
import numpy as np
import pyuff

t = 0.25 + 0.125 * np.arange(8)
i = np.arange(8)
channels = [
    ("torque", np.array([1.5, -2.25, 0.125, 3, 4.125, -0.0625, 1024.5, 7]), "N m", 1),
    ("speed", 100 + 2.5 * i, "rpm", 0),
    ("accel", (-1.0) ** i * (i + 0.5) / 4, "m/s^2", 1),
]


def dataset(name, data, unit, binary):
    return pyuff.prepare_58(func_type=1, id1=name, rsp_node=1, rsp_dir=3, ref_node=0, ref_dir=0,
                            data=data, x=t, abscissa_spacing=1, binary=binary,
                            abscissa_spec_data_type=17, abscissa_axis_units_lab="s",
                            ordinate_axis_units_lab=unit, orddenom_spec_data_type=0)




def write(path, sets):
    # pyuff 2.5.8 truncates the file when it switches to binary in mode
    # "overwrite" (losing the ASCII header just written), so start from an
    # empty file and add every dataset.
    open(path, "w").close()
    pyuff.UFF(path).write_sets(sets, mode="add")


write("binary_mixed.uff", [dataset(*c) for c in channels])
write("ascii_same.uff", [dataset(n, d, u, 0) for n, d, u, _ in channels])
z = (i + 0.5) - 0.25j * i
write("complex_binary.uff", [dataset("volts", z, "V", 1)])
write("complex_ascii.uff", [dataset("volts", z, "V", 0)])
