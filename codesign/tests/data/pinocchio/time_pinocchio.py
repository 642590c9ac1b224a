"""Times Pinocchio (from Python) on the vendored UR5 for comparison with `cargo bench -p solvers --bench rbd`.

Run from the repository root: python codesign/tests/data/pinocchio/time_pinocchio.py
The empty-call and pin.integrate lines bound the Python/binding overhead included in each figure.
"""
import timeit, numpy as np, pinocchio as pin
m=pin.buildModelFromUrdf('problems/robots/ur5/ur5_robot.urdf'); d=m.createData()
q=np.array([0.1,-0.7,1.2,0.3,-0.4,0.9]); v=np.array([0.5,-0.2,0.1,0.3,0.0,-0.6]); tau=np.array([1.0,20.0,5.0,0.5,0.1,0.0])
def empty(a,b,c,d,e): pass
N=200000
def t(f):
    best=min(timeit.repeat(f, number=N, repeat=5))/N
    return best*1e9
print("empty python call (5 args): %.0f ns" % t(lambda: empty(m,d,q,v,tau)))
print("pin.aba: %.0f ns" % t(lambda: pin.aba(m,d,q,v,tau)))
print("pin.rnea: %.0f ns" % t(lambda: pin.rnea(m,d,q,v,tau)))
print("pin.crba: %.0f ns" % t(lambda: pin.crba(m,d,q)))
print("pin.computeABADerivatives: %.0f ns" % t(lambda: pin.computeABADerivatives(m,d,q,v,tau)))
print("pin.computeGeneralizedGravity: %.0f ns" % t(lambda: pin.computeGeneralizedGravity(m,d,q)))
print("pin.integrate (binding floor: 2 arrays in, 1 out, ~no work): %.0f ns" % t(lambda: pin.integrate(m,q,v)))
try:
    print("pin.aba LOCAL: %.0f ns" % t(lambda: pin.aba(m,d,q,v,tau,pin.Convention.LOCAL)))
    print("pin.aba WORLD: %.0f ns" % t(lambda: pin.aba(m,d,q,v,tau,pin.Convention.WORLD)))
except Exception as e: print("conv", e)
