#!/usr/bin/env python3
"""Writes models/three_piece_driveline.toml: the light-truck driveline of seed 001.

Masses and inertias: seed 001 Table 1. Constraints: seed 001 Table 2.
Tube modes, backlash and tube angles: seed 001 Table 3. Tube lengths: the
data sheet derivation of models/README.md (L from mass). The
layout (where parts sit) is an assumption the paper leaves open; this
script is its one place: change a rule here and rerun it.

World frame: x rearwards along the driveline from the clutch, y to the
left, z up; metres.
"""
import math
import os

DEG = math.pi / 180.0
T1 = "seed 001 table 1"


def rot_y(a):
    return [math.cos(a), 0.0, -math.sin(a)]


def unit(v):
    n = math.sqrt(sum(c * c for c in v))
    return [c / n for c in v]


def add(p, d, s):
    return [p[i] + s * d[i] for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def fmt(v):
    return "[" + ", ".join(f"{c:.6f}" for c in v) + "]"


# Tube directions: Table 3 angles about y (4.5, 4.9, 2.8 deg) and about z
# (1.5 deg, third tube); a positive angle about y tilts the tube down
# towards the rear axle.
d1 = rot_y(4.5 * DEG)
d2 = rot_y(4.9 * DEG)
a3y, a3z = 2.8 * DEG, 1.5 * DEG
d3 = unit([math.cos(a3y) * math.cos(a3z), math.cos(a3y) * math.sin(a3z), -math.sin(a3y)])
# Axle pinion axis: horizontal (assumption: pinion angle equal to the rear
# axle's, drive line enters the axle level).
dx = [1.0, 0.0, 0.0]

L1, L2, L3 = 0.589, 0.432, 0.574  # data sheet, L from mass
R1, R2, R3 = 0.03862, 0.03672, 0.03680  # data sheet, mean radius from Ixx

pos = {}
# Gearbox (assumption: a countershaft gearbox 0.62 m long, countershaft
# 75 mm below the main shaft as in the second-gear data of DESIGN.md).
pos["input_shaft"] = [0.10, 0.0, 0.0]
pos["main_shaft"] = [0.30, 0.0, 0.0]
pos["countershaft"] = [0.30, 0.0, -0.075]
pos["output_shaft"] = [0.50, 0.0, 0.0]
pos["output_flange"] = [0.62, 0.0, 0.0]
pos["front_input_flange"] = [0.64, 0.0, 0.0]
P1 = [0.66, 0.0, 0.0]
E1 = add(P1, d1, L1)
pos["front_tube"] = P1
pos["front_output_flange"] = add(E1, d1, 0.02)
pos["flange_yoke_1"] = add(E1, d1, 0.05)
C1 = add(E1, d1, 0.08)
pos["spider_1"] = C1
pos["middle_yoke"] = add(C1, d2, 0.03)
P2 = add(C1, d2, 0.06)
E2 = add(P2, d2, L2)
pos["middle_tube"] = P2
pos["middle_output_flange"] = add(E2, d2, 0.02)
pos["flange_yoke_2"] = add(E2, d2, 0.05)
C2 = add(E2, d2, 0.08)
pos["spider_2"] = C2
pos["slip_yoke"] = add(C2, d3, 0.05)
pos["male_spline"] = add(C2, d3, 0.15)
P3 = add(C2, d3, 0.25)
E3 = add(P3, d3, L3)
pos["rear_tube"] = P3
pos["rear_output_flange"] = add(E3, d3, 0.02)
C3 = add(E3, d3, 0.05)
pos["spider_3"] = C3
pos["axle_yoke"] = add(C3, dx, 0.03)
pos["axle_flange"] = add(C3, dx, 0.06)
pos["pinion_shaft"] = add(C3, dx, 0.15)
# Crown wheel centre: 0.25 m behind the U-joint, 40 mm below the pinion
# axis (hypoid offset assumption); axle along y.
AX = add(add(C3, dx, 0.25), [0, 0, 1], -0.04)
pos["crown_wheel"] = add(AX, [0, 1, 0], 0.08)
pos["diff_case"] = AX
pos["side_gear_right"] = add(AX, [0, 1, 0], -0.05)
pos["side_gear_left"] = add(AX, [0, 1, 0], 0.05)
pos["side_gear_front"] = add(AX, [1, 0, 0], -0.03)
pos["side_gear_back"] = add(AX, [1, 0, 0], 0.03)
pos["side_gear_shaft"] = AX
pos["left_half_shaft"] = add(AX, [0, 1, 0], 0.40)
pos["right_half_shaft"] = add(AX, [0, 1, 0], -0.40)
pos["left_vehicle_inertia"] = add(AX, [0, 1, 0], 0.78)
pos["right_vehicle_inertia"] = add(AX, [0, 1, 0], -0.78)

# Vehicle inertia on each half-shaft: J + M R^2 (data sheet section 1):
# laden light truck M = 2500 kg (assumption: a 3.5 t class light truck,
# half laden), rolling radius R = 0.36 m (assumption: 235/75 R16 tyre),
# wheel own inertia J = 1.5 kg m^2 (assumption).
M_VEH, R_ROLL, J_WHEEL = 2500.0, 0.36, 1.5
J_EQ = J_WHEEL + 0.5 * M_VEH * R_ROLL ** 2

# name, Table 1 reference, description, mass, [Ixx, Iyy, Izz], rotation
parts = [
    ("input_shaft", 1, "Transmission input shaft", 1.82, [9.16e-4, 7.59e-3, 7.59e-3], None),
    ("main_shaft", 2, "Transmission main shaft", 1.79, [4.39e-4, 3.84e-3, 3.84e-3], None),
    ("countershaft", 3, "Transmission countershaft", 3.15, [8.11e-4, 1.85e-2, 1.85e-2], None),
    ("output_shaft", 4, "Transmission output shaft", 1.83, [4.11e-4, 8.41e-3, 8.41e-3], None),
    ("output_flange", 5, "Transmission output flange", 1.02, [1.30e-3, 9.80e-4, 9.80e-4], None),
    ("front_input_flange", 6, "First driveshaft input flange", 1.04, [1.25e-3, 7.51e-4, 7.51e-4], 4.5),
    ("front_tube", 7, "First driveshaft tube", 1.85, [2.76e-3, 6.28e-2, 6.25e-2], 4.5),
    ("front_output_flange", 8, "First driveshaft output flange", 0.97, [5.27e-4, 9.63e-4, 9.13e-4], 4.5),
    ("flange_yoke_1", 9, "Flange yoke", 0.85, [7.58e-4, 1.00e-3, 5.05e-4], 4.5),
    ("spider_1", 10, "Spider", 0.29, [1.37e-4, 7.68e-5, 7.68e-5], 4.5),
    ("middle_yoke", 11, "Second driveshaft yoke", 0.95, [1.09e-3, 5.51e-4, 1.00e-3], 4.9),
    ("middle_tube", 12, "Second driveshaft tube", 1.29, [1.74e-3, 2.12e-2, 2.12e-2], 4.9),
    ("middle_output_flange", 13, "Second driveshaft output flange", 0.97, [5.27e-4, 9.13e-4, 9.63e-4], 4.9),
    ("flange_yoke_2", 14, "Flange yoke", 0.85, [7.58e-4, 5.05e-4, 1.00e-3], 4.9),
    ("spider_2", 15, "Spider", 0.29, [1.37e-4, 7.68e-5, 7.68e-5], 4.9),
    ("slip_yoke", 16, "Yoke female slip spline", 1.16, [8.72e-4, 3.37e-3, 3.00e-3], "d3"),
    ("male_spline", 17, "Male spline", 1.76, [6.79e-4, 6.69e-3, 6.73e-3], "d3"),
    ("rear_tube", 18, "Third driveshaft tube", 1.72, [2.33e-3, 4.99e-2, 4.99e-2], "d3"),
    ("rear_output_flange", 19, "Third driveshaft output flange", 0.80, [9.42e-4, 8.62e-4, 4.57e-4], "d3"),
    ("spider_3", 20, "Spider", 0.35, [1.87e-4, 1.04e-4, 1.04e-4], None),
    ("axle_yoke", 21, "Yoke", 0.82, [1.32e-3, 1.05e-3, 5.77e-4], None),
    ("axle_flange", 22, "Axle flange", 1.24, [2.34e-3, 1.25e-3, 1.22e-3], None),
    ("pinion_shaft", 23, "Axle drive pinion shaft", 2.63, [1.11e-3, 9.03e-3, 9.03e-3], None),
    ("crown_wheel", 24, "Crown wheel-driven gear", 4.80, [2.00e-2, 3.93e-2, 2.00e-2], None),
    ("diff_case", 25, "Axle differential case", 5.62, [1.81e-2, 1.90e-2, 2.14e-2], None),
    ("side_gear_right", 26, "Right-hand side gear (1)", 0.57, [2.58e-4, 4.33e-4, 2.58e-4], None),
    ("side_gear_left", 27, "Left-hand side gear (3)", 0.57, [2.58e-4, 4.33e-4, 2.58e-4], None),
    ("side_gear_front", 28, "Front side gear (4)", 0.25, [1.03e-4, 5.89e-5, 1.03e-4], None),
    ("side_gear_back", 29, "Back side gear (2)", 0.25, [1.03e-4, 5.89e-5, 1.03e-4], None),
    # Row 30 as printed (Izz = 2.25e-5) breaks the triangle inequality
    # (Iyy = 4.72e-4 > Ixx + Izz), which no body can have; read as a rod
    # along x (polar 2.25e-5, transverse 4.72e-4 twice: L = 0.125 m,
    # r = 11 mm for 0.36 kg), i.e. Izz = Iyy.
    ("side_gear_shaft", 30, "Side gear shaft", 0.36, [2.25e-5, 4.72e-4, 4.72e-4], None),
    ("left_half_shaft", 31, "Left half-shaft", 11.44, [0.89, 1.49e-2, 0.89], None),
    ("right_half_shaft", 32, "Right half-shaft", 11.44, [0.89, 1.49e-2, 0.89], None),
]
tubes = {
    "front_tube": ("front_tube", L1, R1),
    "middle_tube": ("middle_tube", L2, R2),
    "rear_tube": ("rear_tube", L3, R3),
}

out = []
w = out.append
w("# The three-piece light-truck driveline of seed 001 (clonk).")
w("# Written by models/layout/three_piece_layout.py; edit the script, not this file.")
w("# Frame: x rearwards along the driveline, y left, z up; SI unless a unit is written.")
w("# Provenance: masses and inertias seed 001 Table 1; joints Table 2; tube modes,")
w("# backlash and tube angles Table 3; applied torque Table 4; tube lengths the data")
w("# sheet (L from mass); positions are a layout assumption (see the script).")
w("")
w("[model]")
w('name = "three_piece_driveline"')
w('description = "Seed 001 light-truck three-piece driveline: 35 parts, 35 constraints, three Craig-Bampton tubes, two gear sets with backlash"')
w('gravity = ["0 m/s^2", "0 m/s^2", "-9.81 m/s^2"]')
w('provenance = "seed 001 tables 1-4; layout: models/layout/three_piece_layout.py"')
w("")


def rotation_line(r):
    if r is None:
        return None
    if r == "d3":
        return ('rotation = [{ axis = [0, 1, 0], angle = "2.8 deg" }, { axis = [0, 0, 1], angle = "1.5 deg" }]'
                '  # provenance: seed 001 table 3 (third tube about y, then about z)')
    tube = "first" if r == 4.5 else "second"
    return f'rotation = {{ axis = [0, 1, 0], angle = "{r} deg" }}  # provenance: seed 001 table 3 ({tube} tube about y)'


for name, ref, desc, m, I, r in parts:
    w("[[part]]")
    w(f'name = "{name}"')
    w(f'description = "{desc}"')
    w(f'mass = {{ value = "{m} kg", provenance = "{T1} row {ref}" }}')
    note = f"{T1} row {ref} (principal, about the centre of mass)"
    if ref == 30:
        note = (f"{T1} row 30 with Izz corrected from 2.25e-5 to Iyy: as printed the tensor breaks the "
                "triangle inequality; a rod along x (L = 0.125 m, r = 11 mm) has Iyy = Izz")
    w(f'inertia = {{ value = ["{I[0]:.3e} kg m^2", "{I[1]:.3e} kg m^2", "{I[2]:.3e} kg m^2"], provenance = "{note}" }}')
    w(f"position = {fmt(pos[name])}  # provenance: layout assumption (script)")
    rl = rotation_line(r)
    if rl:
        w(rl)
    if name in tubes:
        comp, L, R = tubes[name]
        w(f"cm = [{L / 2:.4f}, 0, 0]  # provenance: derived, mid-length of the tube (L from mass, data sheet)")
        w(f'component = "{comp}"')
        w("[[part.marker]]")
        w('name = "end_a"')
        w("at = [0, 0, 0]")
        w('interface = "end_a"')
        w("[[part.marker]]")
        w('name = "end_b"')
        w(f"at = [{L:.4f}, 0, 0]  # provenance: data sheet tube length (L from mass)")
        w('interface = "end_b"')
        w("[[part.marker]]")
        w('name = "mid"')
        w(f"at = [{L / 2:.4f}, {R:.5f}, 0]  # provenance: the component's output node `mid` (wall at mid-span on +y: data-sheet L/2, R)")
        w('interface = "mid"')
    w("")

for name, ref in [("left_vehicle_inertia", 33), ("right_vehicle_inertia", 34)]:
    w("[[part]]")
    w(f'name = "{name}"')
    w(f'description = "{"Left" if "left" in name else "Right"} vehicle inertia: J + M R^2 on the half-shaft (seed 001 table 1 row {ref}: depends on vehicle loading)"')
    w('mass = { value = "30 kg", provenance = "assumption: wheel, tyre and hub of a light truck" }')
    w(f'inertia = {{ value = ["{J_EQ / 2:.3f} kg m^2", "{J_EQ:.3f} kg m^2", "{J_EQ / 2:.3f} kg m^2"], '
      f'provenance = "derived: Iyy = J + (M/2) R^2 with M = {M_VEH:.0f} kg, R = {R_ROLL} m, J = {J_WHEEL} kg m^2 (assumptions, laden state); Ixx = Izz = Iyy/2 (thin disc) keeps the tensor physical" }}')
    w(f"position = {fmt(pos[name])}  # provenance: layout assumption (script)")
    w("")

w("[[part]]")
w('name = "ground"')
w('description = "Ground (seed 001 table 1 row 35): gearbox housing, axle housing and body"')
w("ground = true")
w("")

# Components: the three tube superelements (seed 001 table 3).
for comp in ["front_tube", "middle_tube", "rear_tube"]:
    w("[[component]]")
    w(f'name = "{comp}"')
    w(f'file = "{comp}.toml"')
    w("")

# Joints (seed 001 table 2), with their reference numbers.
cross1 = [0.0, 1.0, 0.0]
joints = []


def J(ref, name, kind, i, j, at, axis=None, note=None):
    joints.append((ref, name, kind, i, j, at, axis, note))


x = [1, 0, 0]
y = [0, 1, 0]
z = [0, 0, 1]
J(1, "input_main", "fixed", "input_shaft", "main_shaft", [0.20, 0, 0])
J(2, "main_bearing", "revolute", "main_shaft", "ground", pos["main_shaft"], x)
J(3, "counter_bearing", "revolute", "countershaft", "ground", pos["countershaft"], x)
J(4, "output_bearing", "revolute", "output_shaft", "ground", pos["output_shaft"], x)
J(5, "output_flange_fix", "fixed", "output_shaft", "output_flange", pos["output_flange"])
J(6, "front_tube_in", "fixed", "front_input_flange", "front_tube.end_a", P1)
J(7, "front_tube_out", "fixed", "front_tube.end_b", "front_output_flange", E1)
J(8, "front_flange_yoke", "fixed", "front_output_flange", "flange_yoke_1", pos["flange_yoke_1"])
J(9, "ujoint1_a", "revolute", "flange_yoke_1", "spider_1", C1, unit(cross(d1, z)), "cross arm normal to the first tube (in-phase yokes)")
J(10, "ujoint1_b", "revolute", "spider_1", "middle_yoke", C1, unit(cross(unit(cross(d1, z)), d2)), "second cross arm, normal to the first arm and the second tube")
J(11, "middle_tube_in", "fixed", "middle_yoke", "middle_tube.end_a", P2)
J(12, "middle_tube_out", "fixed", "middle_tube.end_b", "middle_output_flange", E2)
J(13, "middle_flange_yoke", "fixed", "middle_output_flange", "flange_yoke_2", pos["flange_yoke_2"])
J(14, "ujoint2_a", "revolute", "flange_yoke_2", "spider_2", C2, unit(cross(d2, z)), "cross arm normal to the second tube")
J(15, "ujoint2_b", "revolute", "spider_2", "slip_yoke", C2, unit(cross(unit(cross(d2, z)), d3)), "second cross arm")
J(16, "slip_spline", "translational", "slip_yoke", "male_spline", pos["male_spline"], d3, "plunge along the third tube")
J(17, "rear_tube_in", "fixed", "male_spline", "rear_tube.end_a", P3)
J(18, "rear_tube_out", "fixed", "rear_tube.end_b", "rear_output_flange", E3)
J(19, "ujoint3_a", "revolute", "rear_output_flange", "spider_3", C3, unit(cross(d3, z)), "cross arm normal to the third tube")
J(20, "ujoint3_b", "revolute", "spider_3", "axle_yoke", C3, unit(cross(unit(cross(d3, z)), dx)), "second cross arm")
J(21, "axle_yoke_fix", "fixed", "axle_yoke", "axle_flange", pos["axle_flange"])
J(22, "pinion_bearing", "revolute", "axle_flange", "ground", pos["axle_flange"], dx)
J(23, "pinion_fix", "fixed", "axle_flange", "pinion_shaft", pos["pinion_shaft"])
J(25, "crown_case", "fixed", "crown_wheel", "diff_case", AX)
J(26, "crown_bearing", "revolute", "crown_wheel", "ground", AX, y)
J(27, "case_side_right", "fixed", "diff_case", "side_gear_right", pos["side_gear_right"])
J(28, "case_side_left", "fixed", "diff_case", "side_gear_left", pos["side_gear_left"])
J(29, "case_side_shaft", "fixed", "diff_case", "side_gear_shaft", AX)
J(30, "side_shaft_front", "fixed", "side_gear_shaft", "side_gear_front", pos["side_gear_front"])
J(31, "side_shaft_back", "fixed", "side_gear_shaft", "side_gear_back", pos["side_gear_back"])
J(32, "right_half", "fixed", "side_gear_right", "right_half_shaft", pos["side_gear_right"])
J(33, "left_half", "fixed", "side_gear_left", "left_half_shaft", pos["side_gear_left"])
J(34, "right_vehicle", "fixed", "right_half_shaft", "right_vehicle_inertia", pos["right_vehicle_inertia"])
J(35, "left_vehicle", "fixed", "left_half_shaft", "left_vehicle_inertia", pos["left_vehicle_inertia"])

for ref, name, kind, i, j, at, axis, note in joints:
    w("[[joint]]")
    w(f'name = "{name}"')
    w(f'kind = "{kind}"  # provenance: seed 001 table 2 row {ref}')
    w(f'i = "{i}"')
    w(f'j = "{j}"')
    w(f"at = {fmt(at)}  # provenance: layout assumption (script)")
    if axis is not None:
        w(f"axis = {fmt(axis)}" + (f"  # {note}" if note else ""))
    w("")

w("# Seed 001 table 2 row 24: the final drive as a coupler of the pinion and")
w("# crown-wheel bearings (pinion speed = ratio x crown-wheel speed).")
w("[[coupler]]")
w('name = "final_drive"')
w('joints = ["pinion_bearing", "crown_bearing"]')
w('ratio = { value = 3.73, provenance = "assumption: a common light-truck final-drive ratio; table 2 gives the coupler, not its ratio" }')
w("")

w("# Seed 001 table 3 rows 4-5 (backlash) and table 4 rows 2-3 (gear impact")
w("# forces). Which shafts each set joins is an assumption: power flows main")
w("# shaft -> fourth set -> countershaft -> second set -> output shaft.")
for name, pin, whl in [("fourth", "main_shaft", "countershaft"), ("second", "countershaft", "output_shaft")]:
    w("[[gear_pair]]")
    w(f'name = "{name}"')
    w(f'file = "gear_{name}.toml"')
    w(f'pinion = "{pin}"')
    w(f'wheel = "{whl}"')
    w("")

w("# Force elements. Table 2 lists no constraint between the transmission output")
w("# flange (row 5) and the driveshaft input flange (row 6), and none for the")
w("# centre bearings; the bolted flange and the two centre bearings are stiff")
w("# bushings here, which leave the Gruebler count at the paper's.")
w("[[force]]")
w('name = "tip_in"')
w('kind = "torque"')
w('i = "input_shaft"')
w('j = "ground"')
w("axis = [1, 0, 0]")
w('law = { kind = "ramp", value = "145 N m", t0 = "0 s", t1 = "200 ms", provenance = "seed 001 table 4 row 1 and section 4: 145 N m over 200 ms" }')
w("")
w("[[force]]")
w('name = "flange_bolts"')
w('kind = "bushing"')
w('i = "output_flange"')
w('j = "front_input_flange"')
w("stiffness6 = [1e9, 1e9, 1e9, 1e7, 1e7, 1e7]  # provenance: assumption, a bolted flange pair an order stiffer than the tubes (N/m x3, N m/rad x3)")
w("damping6 = [1e3, 1e3, 1e3, 10, 10, 10]  # provenance: assumption, light joint damping")
w("")
for name, part in [("centre_bearing_1", "front_output_flange"), ("centre_bearing_2", "middle_output_flange")]:
    w("[[force]]")
    w(f'name = "{name}"')
    w('kind = "bushing"')
    w(f'i = "{part}"')
    w('j = "ground"')
    w("stiffness6 = [2e6, 2e6, 2e6, 0, 0, 0]  # provenance: assumption, rubber-isolated centre bearing, radial 2 MN/m; free in rotation")
    w("damping6 = [200, 200, 200, 0, 0, 0]  # provenance: assumption")
    w("")
for side in ["left", "right"]:
    w("[[force]]")
    w(f'name = "rolling_resistance_{side}"')
    w('kind = "road_load"')
    w(f'i = "{side}_vehicle_inertia"')
    w("axis = [0, 1, 0]")
    w('coefficient = { value = 0.012, provenance = "assumption: light-truck tyre on asphalt" }')
    w(f'mass = {{ value = "{M_VEH / 2:.0f} kg", provenance = "assumption: half the laden vehicle mass per driven side" }}')
    w(f'radius = {{ value = "{R_ROLL} m", provenance = "assumption: rolling radius" }}')
    w("")

w("# Sensors: the channels of seed 001 figures 6-8.")
sensors = [
    ("input_torque", "torque", 'force = "tip_in"', None),
    ("main_shaft_speed", "angular_velocity", 'joint = "main_bearing"', None),
    ("fourth_mesh", "mesh_deflection", 'force = "fourth"', None),
    ("second_mesh", "mesh_deflection", 'force = "second"', None),
    ("front_tube_lateral", "acceleration", 'at = "front_tube.end_b"', [0, 1, 0]),
    ("middle_tube_lateral", "acceleration", 'at = "middle_tube.end_b"', [0, 1, 0]),
    ("rear_tube_lateral", "acceleration", 'at = "rear_tube.end_b"', [0, 1, 0]),
    ("front_tube_wall", "acceleration", 'at = "front_tube.mid"', [0, 1, 0]),
    ("middle_tube_wall", "acceleration", 'at = "middle_tube.mid"', [0, 1, 0]),
    ("rear_tube_wall", "acceleration", 'at = "rear_tube.mid"', [0, 1, 0]),
    ("crown_wheel_speed", "angular_velocity", 'joint = "crown_bearing"', None),
]
for name, q, where, d in sensors:
    w("[[sensor]]")
    w(f'name = "{name}"')
    w(f'quantity = "{q}"')
    w(where)
    if d:
        w(f"direction = {d}")
    w("")

w("[[load_case]]")
w('name = "tip_in"')
w('description = "Seed 001 section 4: 145 N m tip-in; 140 ms simulated"')
w('duration = { value = "140 ms", provenance = "seed 001 section 4: 140 ms in 140 000 steps" }')
w('initial = "assembled"')
w('output_rate = { value = "50 kHz", provenance = "assumption: 10x the 5 kHz top of the clonk band (data sheet)" }')
w('integrator = { rho_inf = 0.8, max_step = "1 us", tolerance = 1e-6 }  # provenance: max step from seed 001 (140 ms / 140 000 steps)')
w("[[load_case.speed]]")
w('joint = "main_bearing"')
w('value = { value = "1500 rpm", provenance = "assumption: the top of the speed range the driveline runs at (issue 5)" }')

here = os.path.dirname(os.path.abspath(__file__))
path = os.path.join(here, "..", "three_piece_driveline.toml")
tmp = path + ".tmp"
with open(tmp, "w") as f:
    f.write("\n".join(out) + "\n")
os.replace(tmp, path)
print("wrote", os.path.normpath(path))
