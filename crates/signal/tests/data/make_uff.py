#!/usr/bin/env python3
"""Writes the UFF58 fixtures of tests/recording.rs with pyuff 2.5.8 (PyPI),
an independent implementation of the Universal File Format, so that the
reader is tested against files it did not write itself.

    pip install pyuff==2.5.8 && python3 make_uff.py

two_channels.uff: two real, evenly spaced time histories (double precision,
4E20.11), 50 samples at dx = 0.002 s from x0 = 0.1 s:
  torque_in  = 12.5 sin(2 pi 10 t)        [N m]   (response node 1, dir 3)
  accel_case = 0.25 cos(2 pi 20 t) + 0.1  [m/s^2] (response node 7, dir 2)
single_uneven.uff: one single-precision (6E13.5) unevenly spaced history
  of 7 samples, x = 0, 0.001, 0.003, 0.006, 0.010, 0.015, 0.021 s, y = 1 .. 7 [N].
"""
import numpy as np
import pyuff

t = 0.1 + 0.002 * np.arange(50)
sets = [
    pyuff.prepare_58(func_type=1, id1="torque_in", rsp_node=1, rsp_dir=3, ref_node=0, ref_dir=0,
                     data=12.5 * np.sin(2 * np.pi * 10 * t), x=t, abscissa_spacing=1,
                     abscissa_spec_data_type=17, abscissa_axis_units_lab="s",
                     ordinate_axis_units_lab="N m", orddenom_spec_data_type=0),
    pyuff.prepare_58(func_type=1, id1="accel_case", rsp_node=7, rsp_dir=2, ref_node=0, ref_dir=0,
                     data=0.25 * np.cos(2 * np.pi * 20 * t) + 0.1, x=t, abscissa_spacing=1,
                     abscissa_spec_data_type=17, abscissa_axis_units_lab="s",
                     ordinate_axis_units_lab="m/s^2", orddenom_spec_data_type=0),
]
uff = pyuff.UFF("two_channels.uff")
uff.write_sets(sets, mode="overwrite")

x = np.array([0, 0.001, 0.003, 0.006, 0.010, 0.015, 0.021])
s = pyuff.prepare_58(func_type=1, id1="force_uneven", rsp_node=3, rsp_dir=1, ref_node=0, ref_dir=0,
                     data=np.arange(1.0, 8.0), x=x, abscissa_spacing=0, ord_data_type=2,
                     abscissa_spec_data_type=17, abscissa_axis_units_lab="s",
                     ordinate_axis_units_lab="N", orddenom_spec_data_type=0)
uff = pyuff.UFF("single_uneven.uff")
uff.write_sets([s], mode="overwrite", force_double=False)
