#!/usr/bin/env python3
"""Precision of a float32 "difference form" of the ground-truth flow against the float64 one.

Why it exists: the form u = f (dX - x dZ) / Z_k, dP = (R - I) P + t, in float would make gt
about twice as fast; this measures what it would cost in accuracy (docs/groundtruth-notes.md).
Run with Debian numpy: /usr/bin/python3 tests/bench/gt_float_precision.py
"""
import numpy as np
rng=np.random.default_rng(1)
W,H=320,240; f=W/2/np.tan(np.radians(30)); cx,cy=W/2,H/2
i,j=np.meshgrid(np.arange(W)+0.5,np.arange(H)+0.5)
def rot(w):
    th=np.linalg.norm(w); k=w/th; K=np.array([[0,-k[2],k[1]],[k[2],0,-k[0]],[-k[1],k[0],0]])
    return np.eye(3)+np.sin(th)*K+(1-np.cos(th))*K@K
worst=0
for trial in range(40):
    Z=np.exp(rng.uniform(np.log(2),np.log(5000),(H,W))).astype(np.float32)
    s=rng.choice([0.001,0.01,0.05,0.2])
    w=rng.normal(size=3)*s; t=rng.normal(size=3)*rng.choice([0.1,1,5])
    R=rot(w)
    # exact double
    xn=(i-cx)/f; yn=(j-cy)/f
    P=np.stack([xn*Z,yn*Z,Z.astype(np.float64)])
    Pk=np.einsum('ab,bhw->ahw',R,P)+t[:,None,None]
    u_ex=f*Pk[0]/Pk[2]+cx-i; v_ex=f*Pk[1]/Pk[2]+cy-j
    # float difference form
    F=np.float32
    A=(R-np.eye(3)).astype(F); tf=t.astype(F); ff=F(f)
    xs=(i-cx).astype(F); ys=(j-cy).astype(F)
    xnf=(xs/ff).astype(F); ynf=(ys/ff).astype(F)
    Zf=Z
    ad=[A[r,0]*xnf+A[r,1]*ynf+A[r,2] for r in range(3)]
    d=[Zf*ad[r]+tf[r] for r in range(3)]
    Zk=Zf+d[2]
    nu=d[0]-xnf*d[2]; nv=d[1]-ynf*d[2]
    r=F(1)/Zk
    uf=(ff*nu)*r; vf=(ff*nv)*r
    ok=Pk[2]>0
    e=np.maximum(np.abs(uf-u_ex),np.abs(vf-v_ex))[ok]
    mag=np.hypot(u_ex,v_ex)[ok]
    rel=(e/(1e-3+mag)).max()
    # double-kernel output error (float storage)
    es=np.maximum(np.abs(u_ex.astype(F)-u_ex),np.abs(v_ex.astype(F)-v_ex))[ok]
    print(f"s={s:5} |t|={np.linalg.norm(t):6.2f} maxflow={mag.max():8.2f} maxerr={e.max():.2e} rel={rel:.2e} storage={es.max():.2e}")
