"""Stress test of completeness: every chart point (theta, phi) must be found by the batched
solver at (Ma, cos psi) = chart(theta, phi). 60 swimmers (the 5 shipped and 55 random ones) x
3000 points, including the special lines theta = theta0 (L = 0), phi = pi/2 and phi ~ 0.
Run: python bench/stress_completeness.py  (prints the number of misses; 0 expected).
"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
import math

import numpy as np
from conftest import random_swimmer

import symswim as s

bad=0; tot=0
for seed in range(60):
    rng=np.random.default_rng(seed)
    sw = random_swimmer(rng, symmetric=seed%3==0) if seed>=5 else s.load_swimmer(['A','B','meshkati2014','morozov2017-90','morozov2017-122.7'][seed])
    ch=s.Chart(sw)
    n=3000
    th=rng.uniform(-math.pi,math.pi,n); ph=rng.uniform(0,math.pi,n)
    # include special values
    th[:100]=ch.invariants.theta0; ph[100:200]=math.pi/2; ph[200:300]=rng.uniform(0,1e-6,100)
    Ma,cp,_,_=ch.evaluate('chart',th,ph)
    b=s.solve_batch(ch,Ma,cp)
    d=np.abs(np.angle(np.exp(1j*(b.theta-th[:,None]))))+np.abs(b.phi-ph[:,None])
    found=np.nanmin(np.where(np.isfinite(d),d,np.inf),axis=1)<1e-6
    odd=(b.count%2)!=0
    tot+=n
    if (~found).sum() or odd.sum():
        bad+=(~found).sum()
        k=np.flatnonzero(~found)[:3]
        print(seed, 'missed', (~found).sum(), 'odd', odd.sum(), [(th[j],ph[j],Ma[j],cp[j],b.count[j]) for j in k])
print('total',tot,'missed',bad)
