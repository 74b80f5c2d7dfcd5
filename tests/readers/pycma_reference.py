"""pycma's figures for crashsweep's CMA-ES (tests/cmaes.rs): evaluations to 1e-8 on the 10-D
sphere (from 1, sigma 0.5) and Rosenbrock (from 0, sigma 0.5) for seeds 1..10 (null: not
reached), and on the 10-D Rastrigin (from a uniform draw in [-5, 5], sigma 2) with IPOP (9
restarts, the population doubled) and 2e5 evaluations, how many seeds reach 1e-8; and its
default bound transformation at points in and around several boxes. JSON on stdout."""
import json

import cma
import numpy as np

def rosen(x): x=np.asarray(x); return float(sum(100*(x[1:]-x[:-1]**2)**2+(1-x[:-1])**2))
def sphere(x): return float(np.sum(np.asarray(x)**2))
def rastrigin(x): x=np.asarray(x); return float(10*len(x)+np.sum(x**2-10*np.cos(2*np.pi*x)))
out={}
for name,f,x0,s0 in [("sphere",sphere,[1.0]*10,0.5),("rosenbrock",rosen,[0.0]*10,0.5)]:
    ev=[]
    for seed in range(1,11):
        es=cma.CMAEvolutionStrategy(x0,s0,{'seed':seed,'ftarget':1e-8,'verbose':-9,'maxfevals':1e6})
        es.optimize(f)
        ev.append(es.result.evaluations if es.result.fbest<=1e-8 else None)
    out[name]=ev
succ=0; ev=[]
for seed in range(1,11):
    rng=np.random.default_rng(seed)
    x0=rng.uniform(-5,5,10)
    r=cma.fmin(rastrigin, x0, 2.0, {'seed':seed,'ftarget':1e-8,'verbose':-9,'maxfevals':2e5}, restarts=9, incpopsize=2)
    succ += r[1] <= 1e-8; ev.append(int(r[3]))
out["rastrigin_success"]=succ; out["rastrigin_evals"]=ev
# Its default bound handling, BoundTransform's box transformation, on points inside, in the
# margins, mirrored and far outside, for bounds of several sizes and signs.
from cma.transformations import BoxConstraintsLinQuadTransformation

transform = []
for lo, hi in [(1.0, 2.0), (1.0, 11.0), (-5.0, 5.0), (-1e3, -10.0), (0.0, 1e-3), (-0.5, 100.0)]:
    w = hi - lo
    xs = list(np.linspace(lo - 3 * w, hi + 3 * w, 401)) + [lo - 1e6 * w, hi + 1e6 * w, lo, hi]
    tf = BoxConstraintsLinQuadTransformation([[lo, hi]])
    transform.append({"lo": lo, "hi": hi, "x": xs, "y": [float(tf([x])[0]) for x in xs]})
out["transform"] = transform
print(json.dumps(out))
