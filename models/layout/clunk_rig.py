#!/usr/bin/env python3
"""Writes models/clunk_rig_case1.toml and clunk_rig_case2.toml (seed 000).

Edit this script, then run it from the repository root:
    python3 models/layout/clunk_rig.py
The identified values below come from
`cargo run --example rig_identify` (see models/README.md).
"""

import math

# --- identified (examples/rig_identify.rs) -------------------
ARM = 0.8838          # lever arm of the masses, m (Table 1 least squares)
DJ1 = 4.1440          # plate inertia m_p a^2, kg m^2 (Table 1 static torques)
J1_CASE1 = 9.16824    # kg m^2
J1_CASE2 = J1_CASE1 - DJ1
J2 = 6.61409e-3
J3 = 8.56736e-3
J4 = 2.88993e-2
K12 = 4.19943e4       # N m/rad
K23 = 2.10882e4
KM = 1.95262e4        # k34 r3^2, N m/rad
N_FD = 3.43359        # r4/r3
K4 = 2.63449e4
D1 = 9.27961          # N m s/rad
C12 = 2.90446e-1
C23 = 1.02716
C4 = 2.98699
MU = 0.11400
# --- assumptions -----------------------------------------------------------
R4 = 0.1118           # ring radius, m: an 8.8 in ring gear (Ford 8.8 axle)
R3 = R4 / N_FD
K34 = KM / R3**2
LASH_DEG = 2.0        # nominal lash, degrees of pinion rotation
LASH = R3 * math.radians(LASH_DEG)
T_RELEASE = 0.1       # s, release instant
T_R = 0.06            # s, transition time (seed 000, Fig. 3)
DURATION = 2.0        # s, as Figs. 10 and 12

# Table 1: run, case, added mass kg, T1, T1s, Tf, Tr, clunk
TABLE1 = [
    (1, 1, 6.67, -158.8, -101, 66, 0.57, "N"),
    (2, 1, 13.3, -218.5, -101, 79, 1.16, "N"),
    (3, 1, 16.0, -241.2, -101, 96, 1.39, "N"),
    (4, 1, 20.0, -275.0, -101, 102, 1.72, "N"),
    (5, 1, 21.3, -286.2, -101, 110, 1.83, "Y"),
    (6, 2, 4.0, -90.0, -55, 40, 0.63, "N"),
    (7, 2, 8.0, -125.0, -55, 54, 1.27, "N"),
    (8, 2, 12.0, -161.0, -55, 67, 1.93, "Y"),
    (9, 2, 16.0, -195.5, -55, 80, 2.55, "Y"),
    (10, 2, 20.0, -228.5, -55, 91, 3.15, "Y"),
    (11, 2, 24.0, -262.5, -55, 104, 3.77, "Y"),
    (12, 2, 28.0, -297.0, -55, 119, 4.40, "Y"),
    (13, 2, 32.6, -334.5, -55, 127, 5.08, "Y"),
]

ID = "derived: examples/rig_identify.rs fit to seed 000 table 3"


def part(name, desc, j, mass, x, prov_j, prov_m):
    return f'''[[part]]
name = "{name}"
description = "{desc}"
mass = {{ value = "{mass} kg", provenance = "{prov_m}" }}
inertia = {{ value = ["{0.6 * j:.6g} kg m^2", "{0.6 * j:.6g} kg m^2", "{j:.6g} kg m^2"], provenance = "Izz {prov_j}; Ixx = Iyy = 0.6 Izz: assumption, they do not enter the torsional model" }}
position = [{x}, 0, 0]  # provenance: layout assumption, bodies spaced along x, all axes +z
'''


def bearing(name, p, x):
    return f'''[[joint]]
name = "{name}"
kind = "revolute"
i = "{p}"
j = "ground"
at = [{x}, 0, 0]
axis = [0, 0, 1]  # provenance: seed 000 fig. 7, every coordinate a rotation; parallel axes (the model is torsional)
'''


def write(case):
    j1 = J1_CASE1 if case == 1 else J1_CASE2
    runs = [r for r in TABLE1 if r[1] == case]
    t1s = runs[0][4]
    out = []
    out.append(f'''# Seed 000 clunk rig (Gurm et al., SAE 2007-01-2233), Case {case}: the 4-DOF
# torsional model of fig. 7 / eq. 1-6 with the identified parameters.
# Written by models/layout/clunk_rig.py; edit the script, not this file.
# Coordinates theta1..theta4 are the joint angles of the four bearings (all
# about +z, the sign convention of eq. 4: x34 = r3 theta3 - r4 theta4).
# Torques are negative as in seed 000 table 1.

[model]
name = "clunk_rig_case{case}"
description = "Seed 000 driveline clunk rig, Case {case} ({'with' if case == 1 else 'without'} steel plates): four bodies, lash at the final drive, dry friction, mass release"
notes = "Gravity is left out: the weights of the torsion bar, plates and added masses enter as the applied torques of table 1."
provenance = "seed 000 eq. 1-6, tables 1-3; parameters identified by examples/rig_identify.rs"

[[part]]
name = "ground"
ground = true

''')
    jp = ("seed 000 table 3 case 1 fit" if case == 1
          else f"case 1 fit minus the plates, {J1_CASE1:.6g} - {DJ1:.5g} (m_p a^2; 2.97 Hz of seed 000 fits it)")
    out.append(part("torsion_bar", "Torsion bar and electromagnet" + (" with the steel plates" if case == 1 else ""),
                    j1, 20.0, 0.0, f"J1 = {j1:.6g} kg m^2, {ID}" if case == 1 else "J1: " + jp,
                    "assumption, not used by the torsional model"))
    out.append(f'''[[part.marker]]
name = "end"
at = [{ARM}, 0, 0]  # provenance: lever arm of the masses, derived from seed 000 table 1 (least squares of T1 - T1s = m g a)
''')
    out.append("\n" + part("upper_flange", "Driveshaft upper flange and joint", J2, 1.5, 0.5,
                           f"J2, {ID}", "assumption, not used"))
    out.append("\n" + part("pinion", "Final-drive pinion with the driveshaft", J3, 2.0, 1.5,
                           f"J3, {ID}", "assumption, not used"))
    out.append("\n" + part("ring_gear", "Final-drive ring gear (crown wheel)", J4, 5.0, 1.6,
                           f"J4, {ID}", "assumption, not used"))
    out.append("\n")
    for name, p, x in [("torsion_bar_bearing", "torsion_bar", 0.0), ("upper_flange_bearing", "upper_flange", 0.5),
                       ("pinion_bearing", "pinion", 1.5), ("ring_bearing", "ring_gear", 1.6)]:
        out.append(bearing(name, p, x) + "\n")
    out.append(f'''[[gear_pair]]
name = "final_drive"
description = "Pinion/ring mesh, constant stiffness with lash (seed 000 eq. 4-5)"
pinion = "pinion"
wheel = "ring_gear"
radii = {{ value = ["{R3:.6g} m", "{R4} m"], provenance = "r4: assumption, an 8.8 in ring gear; r3 = r4/n with n = {N_FD} {ID}" }}
stiffness = {{ value = "{K34:.6g} N/m", provenance = "k34 = (k34 r3^2)/r3^2 = {KM:.6g}/r3^2, {ID}" }}
backlash = {{ value = "{LASH * 1e3:.6g} mm", provenance = "assumption: {LASH_DEG} deg of pinion rotation, r3 x {LASH_DEG} deg (the smallest lash of seed 000 table 4)" }}
mesh_damping = {{ value = 0.0, provenance = "c34 = 0: not resolved by table 3 (a fit with it comes out slightly negative), see rig_identify.rs" }}
restitution = {{ value = 1.0, provenance = "seed 000 uses no impact law: the mesh is the piecewise-linear spring of eq. 4" }}

''')
    springs = [
        ("torsion_bar_shaft", "upper shaft k12, c12", "torsion_bar", "upper_flange", K12, C12, "k12", "c12"),
        ("driveshaft", "driveshaft k23, c23", "upper_flange", "pinion", K23, C23, "k23", "c23"),
    ]
    for name, desc, i, j, k, c, kn, cn in springs:
        out.append(f'''[[force]]
name = "{name}"
kind = "rotational_spring_damper"
description = "{desc} (seed 000 eq. 2)"
i = "{i}"
j = "{j}"
axis = [0, 0, 1]
stiffness = {{ value = "{k:.6g} N m/rad", provenance = "{kn}, {ID}" }}
damping = {{ value = "{c:.6g} N m s/rad", provenance = "{cn}, derived: rig_identify.rs from the table 3 damping ratios" }}

''')
    out.append(f'''[[force]]
name = "axles"
kind = "rotational_spring_damper"
description = "Combined axles k4, c4 to the grounded flanges (seed 000 eq. 2)"
joint = "ring_bearing"
stiffness = {{ value = "{K4:.6g} N m/rad", provenance = "k4, {ID}" }}
damping = {{ value = "{C4:.6g} N m s/rad", provenance = "c4, derived: rig_identify.rs from the table 3 damping ratios" }}

[[force]]
name = "torsion_bar_drag"
kind = "rotational_spring_damper"
description = "Inertial (viscous) drag d1 of the torsion bar (seed 000 eq. 2b)"
joint = "torsion_bar_bearing"
damping = {{ value = "{D1:.6g} N m s/rad", provenance = "d1, derived: rig_identify.rs from the table 3 damping ratios" }}

[[force]]
name = "final_drive_friction"
kind = "friction"
description = "Dry friction of the final drive, T_f = -mu_k sgn(theta4_dot) T_ring with tanh(500 x) for sgn (seed 000 eq. 3)"
joint = "ring_bearing"
coefficient = {{ value = {MU}, provenance = "derived: least squares of seed 000 table 1 Tf over the ring torque n |T1| (rig_identify.rs)" }}
normal_from = "final_drive"
smoothing = {{ value = "0.002 rad/s", provenance = "seed 000: sgn(x) ~ tanh(500 x)" }}

[[force]]
name = "static_torque"
kind = "torque"
description = "Static torque T1s of the torsion bar and magnet{' and plates' if case == 1 else ''}"
i = "torsion_bar"
axis = [0, 0, 1]
law = {{ kind = "constant", value = "{t1s} N m", provenance = "seed 000 table 1, T1s of case {case}" }}

''')
    for run, _, m, t1, _, tf, tr, clunk in runs:
        ta = t1 - t1s
        out.append(f'''[[force]]
name = "added_mass_run{run}"
kind = "torque"
description = "Run {run}: {m} kg released (seed 000 eq. 6, T1a -> 0 over t_r)"
i = "torsion_bar"
axis = [0, 0, 1]
law = {{ kind = "release", from = "{ta:.4g} N m", value = "0 N m", t0 = "{T_RELEASE} s", t1 = "{T_R} s", provenance = "seed 000 table 1 run {run}: T1a = T1 - T1s = {t1} - ({t1s}); t_r = 0.06 s (seed 000, fig. 3); release at {T_RELEASE} s: assumption" }}

[[force]]
name = "friction_hold_run{run}"
kind = "torque"
description = "Run {run}: the measured initial friction torque holding the ring before release (seed 000 eq. 6: T_f initially from table 1), released with the mass"
i = "ring_gear"
axis = [0, 0, 1]
law = {{ kind = "release", from = "{tf} N m", value = "0 N m", t0 = "{T_RELEASE} s", t1 = "{T_R} s", provenance = "seed 000 table 1 run {run}: Tf = {tf} N m; sign opposes the mesh load on the ring; handing it over to eq. 3 over t_r: assumption" }}

''')
    out.append('''# Sensors: the channels of seed 000 figs. 3-6 and 10-13.
[[sensor]]
name = "driveshaft_torque"
quantity = "torque"
force = "driveshaft"
description = "Driveshaft torque k23 (theta2 - theta3) + c23 (rates) (fig. 10a)"

[[sensor]]
name = "axle_torque"
quantity = "torque"
force = "axles"
description = "Combined axle torque k4 theta4 + c4 theta4_dot (fig. 10b)"

[[sensor]]
name = "ring_gear_velocity"
quantity = "angular_velocity"
joint = "ring_bearing"
description = "Ring gear (axle) angular velocity (fig. 11b)"

[[sensor]]
name = "torsion_bar_end_acceleration"
quantity = "acceleration"
at = "torsion_bar.end"
direction = [0, 1, 0]
description = "Tangential acceleration at the overhanging end of the torsion bar (fig. 4)"

[[sensor]]
name = "pinion_acceleration"
quantity = "angular_acceleration"
joint = "pinion_bearing"
description = "Pinion angular acceleration (table 5)"

[[sensor]]
name = "friction_torque"
quantity = "torque"
force = "final_drive_friction"
description = "Final drive friction torque, eq. 3 (fig. 11a)"

[[sensor]]
name = "mesh_force"
quantity = "force"
force = "final_drive"
description = "Mesh force on the line of action (0 inside the lash)"

[[sensor]]
name = "mesh_deflection"
quantity = "mesh_deflection"
force = "final_drive"
description = "Relative mesh displacement x34 = r3 theta3 - r4 theta4 (eq. 4)"

''')
    out.append(f'''[[load_case]]
name = "modal"
description = "The linear model of seed 000 table 3: the mesh closed by the static torque, no friction (clonk eigen)"
duration = {{ value = "1 s", provenance = "assumption" }}
initial = "static"
forces = ["torsion_bar_shaft", "driveshaft", "axles", "torsion_bar_drag", "static_torque"]

''')
    for run, _, m, t1, _, tf, tr, clunk in runs:
        out.append(f'''[[load_case]]
name = "run{run}"
description = "Seed 000 table 1 run {run}: {m} kg, T1 = {t1} N m, Tr = {tr}, measured clunk: {clunk}"
duration = {{ value = "{DURATION} s", provenance = "seed 000 figs. 10 and 12 span 2 s" }}
initial = "static"
forces = ["torsion_bar_shaft", "driveshaft", "axles", "torsion_bar_drag", "final_drive_friction", "static_torque", "added_mass_run{run}", "friction_hold_run{run}"]
output_rate = {{ value = "5 kHz", provenance = "assumption: 10x the highest mode of table 3 (562 Hz)" }}
integrator = {{ rho_inf = 0.8, max_step = "0.2 ms", tolerance = 1e-6 }}  # provenance: assumption, 9 steps per period of the 562 Hz mode

''')
    with open(f"models/clunk_rig_case{case}.toml", "w") as f:
        f.write("".join(out).rstrip() + "\n")


for c in (1, 2):
    write(c)
