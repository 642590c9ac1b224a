"""Reference values for solvers::interp (monotone cubic interpolation) from scipy.

Run from the repository root with numpy/scipy installed:
    python tests/reference/pchip_reference.py
It prints the Rust constants pasted into solvers/src/interp/tests.rs.
"""
import numpy as np
from scipy.interpolate import PchipInterpolator, RegularGridInterpolator

x = np.array([-1.0, -0.6, -0.5, 0.0, 0.2, 0.9, 1.0, 1.7])
y = np.array([2.0, 1.5, 1.5, 0.3, -0.4, -0.4, 0.8, 0.9])
p = PchipInterpolator(x, y)
t = np.array([-1.0, -0.8, -0.55, -0.1, 0.0, 0.13, 0.5, 0.95, 1.3, 1.7])
print("// 1-D: x, y, then (t, value, derivative)")
for ti in t:
    print(f"({float(ti)!r}, {float(p(ti))!r}, {float(p(ti, 1))!r}),")

gx = np.array([-1.0, -0.5, 0.1, 0.6, 1.0])
gy = np.array([-2.0, -1.0, 0.5, 2.0])
z = np.array([[np.tanh(2 * a) * 3 + b * abs(b) * 0.5 + a * b for b in gy] for a in gx])
r = RegularGridInterpolator((gx, gy), z, method="pchip")
pts = [(-0.9, -1.5), (-0.5, 0.0), (0.3, 1.1), (0.95, -1.99), (0.0, 0.5), (1.0, 2.0)]
h = 1e-6
print("// 2-D: (s, t, value, d/ds, d/dt); derivatives by central differences, h = 1e-6")
for s, tt in pts:
    v = float(r([s, tt])[0])
    ds = float((r([min(s + h, 1.0), tt])[0] - r([max(s - h, -1.0), tt])[0]) / (min(s + h, 1.0) - max(s - h, -1.0)))
    dt = float((r([s, min(tt + h, 2.0)])[0] - r([s, max(tt - h, -2.0)])[0]) / (min(tt + h, 2.0) - max(tt - h, -2.0)))
    print(f"({s!r}, {tt!r}, {v!r}, {ds!r}, {dt!r}),")
