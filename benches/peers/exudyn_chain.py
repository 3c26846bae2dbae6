"""The Exudyn side of the rigid-body peer comparison (see examples/chain_peer.rs).

Same model as clonk_mbd::problems::PendulumChain: n links of 0.1 m x 0.01 m x
0.01 m, 0.1 kg each, along x, pinned to the ground at the origin and to each
other by revolute joints about world z, gravity -9.81 m/s^2 along y, released
from rest horizontally. Exudyn's index-3 generalized-alpha (rho_inf = 0.9),
fixed step. Prints one JSON line: wall time of SolveDynamic, the free end and the
end of link 10 (x = 1 m at t = 0), which swings rather than falls freely.

python3 benches/peers/exudyn_chain.py [n [h [t_end [modified]]]]
(`modified`: Exudyn's modified Newton, Jacobian kept over steps, as clonk does)
"""
import json
import sys
import time

import exudyn as exu
from exudyn.utilities import InertiaCuboid

n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
h = float(sys.argv[2]) if len(sys.argv) > 2 else 1e-3
t_end = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0
modified = len(sys.argv) > 4 and sys.argv[4] == "modified"
l, w, m = 0.1, 0.01, 0.1

SC = exu.SystemContainer()
mbs = SC.AddSystem()
ground = mbs.CreateGround(referencePosition=[0, 0, 0])
inertia = InertiaCuboid(density=m / (l * w * w), sideLengths=[l, w, w])
prev = ground
bodies = []
for k in range(n):
    b = mbs.CreateRigidBody(inertia=inertia, referencePosition=[(k + 0.5) * l, 0, 0],
                            gravity=[0, -9.81, 0])
    mbs.CreateRevoluteJoint(bodyNumbers=[prev, b], position=[k * l, 0, 0], axis=[0, 0, 1],
                            useGlobalFrame=True, axisRadius=0.002, axisLength=0.01)
    prev = b
    bodies.append(b)
mbs.Assemble()

s = exu.SimulationSettings()
s.timeIntegration.numberOfSteps = int(round(t_end / h))
s.timeIntegration.endTime = t_end
s.timeIntegration.generalizedAlpha.spectralRadius = 0.9
s.timeIntegration.verboseMode = 0
s.solutionSettings.writeSolutionToFile = False
s.timeIntegration.newton.relativeTolerance = 1e-10
s.timeIntegration.newton.absoluteTolerance = 1e-10
s.timeIntegration.newton.useModifiedNewton = modified
s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
start = time.perf_counter()
exu.SolveDynamic(mbs, s)
wall = time.perf_counter() - start
tip = mbs.GetObjectOutputBody(bodies[-1], exu.OutputVariableType.Position,
                              localPosition=[0.5 * l, 0, 0],
                              configuration=exu.ConfigurationType.Current)
k10 = min(9, n - 1)
p10 = mbs.GetObjectOutputBody(bodies[k10], exu.OutputVariableType.Position,
                              localPosition=[0.5 * l, 0, 0],
                              configuration=exu.ConfigurationType.Current)
print(json.dumps({"code": "exudyn " + exu.__version__, "modified_newton": modified, "n": n, "h": h, "t_end": t_end,
                  "wall_s": wall, "tip": [float(x) for x in tip],
                  "p10": [float(x) for x in p10]}))
