#!/usr/bin/env python3
"""A model of shaders/trig.wgsl and of the Euler kernels, for docs/gpu.md "Precision on any driver".

Evaluates the kernels' formulas in f32 (every + − × correctly rounded, as WGSL guarantees) on a
driver at the limits of WGSL's accuracy table: every builtin sqrt 5 ulp off and every / 2.5 ulp
off, alternating in sign. Prints the largest errors of trig.wgsl's functions, and of Euler angles
to a quaternion and back as rotations against f64. Needs only Python 3: python3 docs/trig_model.py
"""
import math, struct, random
def f(x): return struct.unpack('f', struct.pack('f', x))[0]
def ulp(x):
    x=abs(x); 
    if x==0: return 2**-149
    e=math.frexp(x)[1]; return 2.0**(e-24)
bad=[0]
def bsqrt(x):
    s=math.sqrt(x); bad[0]^=1; return f(s + (2.5 if bad[0] else -2.5)*ulp(s)*1.999)  # ~5 ulp (1/inverseSqrt)
def bdiv(a,b):
    q=a/b; bad[0]^=1; return f(q + (2.5 if bad[0] else -2.5)*ulp(q))
def add(a,b): return f(a+b)
def sub(a,b): return f(a-b)
def mul(a,b): return f(a*b)
DIV_MIN=2**-126; DIV_MAX=2**126
def sqrt_c(x):
    s=bsqrt(x)
    c=add(s, bdiv(sub(x, mul(s,s)), add(s,s)))
    return c if DIV_MIN<=x<=DIV_MAX else s
def div_c(a,b):
    q=bdiv(a,b); c=add(q, bdiv(sub(a, mul(q,b)), b)); return c
P1=f(1.5703125); P2=f(4.837512969970703125e-4); P3=f(7.549790126404332e-8); TOP=f(0.6366197466850281)
def sincos(x):
    k=math.floor(add(mul(x,TOP),0.5))
    r=sub(sub(sub(x, mul(k,P1)), mul(k,P2)), mul(k,P3))
    z=mul(r,r)
    s=add(mul(mul(sub(mul(add(mul(f(-1.9515295891e-4),z), f(8.3321608736e-3)),z), f(1.6666654611e-1)),z),r),r)
    c=add(sub(mul(mul(add(mul(sub(mul(f(2.443315711809948e-5),z), f(1.388731625493765e-3)),z), f(4.166664568298827e-2)),z),z), mul(0.5,z)),1.0)
    q=int(k)&3
    return [(s,c),(c,-s),(-s,-c),(-c,s)][q]
T8=f(0.4142135679721832); QH=f(0.7853965759277344); QL=f(1.5874696828177548e-6)
def atan2_parts(y,x):
    ax,ay=abs(x),abs(y); n=0.0; num,den=ay,ax
    if mul(ay,T8)>ax: n=2.0; num=-ax; den=ay
    elif ay>mul(ax,T8): n=1.0; num=sub(ay,ax); den=add(ay,ax)
    r=div_c(num,den) if den>0 else 0.0
    z=mul(r,r)
    t=add(mul(mul(sub(mul(add(mul(sub(mul(f(8.05374449538e-2),z), f(1.38776856032e-1)),z), f(1.99777106478e-1)),z), f(3.33329491539e-1)),z),r),r)
    if x<0: n=4-n; t=-t
    if y<0: n=-n; t=-t
    return n,t
def from_parts(n,t): return add(mul(n,QH), add(mul(n,QL),t))
random.seed(1)
w=[0]*6
for i in range(200000):
    x=f(random.uniform(-8192,8192) if i%4==0 else random.uniform(-4,4) if i%4==1 else random.uniform(-0.8,0.8)*10**random.uniform(-6,0))
    s,c=sincos(x)
    es=abs(s-math.sin(x)); ec=abs(c-math.cos(x))
    if abs(x)<=math.pi/4:
        w[0]=max(w[0], es/abs(x) if x else 0); w[1]=max(w[1],ec)
    else:
        w[2]=max(w[2],es,ec)
    y=f(random.gauss(0,1)); xx=f(random.gauss(0,1))
    if i%3==0: y=f(y*10**random.uniform(-30,30))
    e=abs(from_parts(*atan2_parts(y,xx))-math.atan2(y,xx))
    n,t=atan2_parts(y,xx); core=abs(n*math.pi/4+t-math.atan2(y,xx))
    w[3]=max(w[3],core); w[4]=max(w[4],e)
    a=f(random.uniform(1e-3,4)); w[5]=max(w[5], abs(sqrt_c(a)-math.sqrt(a))/math.sqrt(a))
u=2**-24
print("sin rel (|x|<=pi/4) %.2fu  cos abs %.2fu  beyond abs %.2e  atan2 core %.2e  atan2 %.2e  sqrt_c rel %.2fu"%(w[0]/u,w[1]/u,w[2],w[3],w[4],w[5]/u))

# --- conversions under the bad driver
def ham(a,b):
    ax,ay,az,aw=a; bx,by,bz,bw=b
    return (sub(add(add(mul(aw,bx),mul(ax,bw)),mul(ay,bz)),mul(az,by)),
            add(add(sub(mul(aw,by),mul(ax,bz)),mul(ay,bw)),mul(az,bx)),
            add(sub(add(mul(aw,bz),mul(ax,by)),mul(ay,bx)),mul(az,bw)),
            sub(sub(sub(mul(aw,bw),mul(ax,bx)),mul(ay,by)),mul(az,bz)))
def hamd(a,b):
    ax,ay,az,aw=a; bx,by,bz,bw=b
    return (aw*bx+ax*bw+ay*bz-az*by, aw*by-ax*bz+ay*bw+az*bx, aw*bz+ax*by-ay*bx+az*bw, aw*bw-ax*bx-ay*by-az*bz)
def elem(axis,ang,d=False):
    if d: s,c=math.sin(ang/2),math.cos(ang/2)
    else: s,c=sincos(mul(ang,0.5))
    q=[0.0,0.0,0.0,c]; q[axis]=s; return tuple(q)
def e2q(ax,ang,intr,d=False):
    q0,q1,q2=[elem(a,x,d) for a,x in zip(ax,ang)]
    h=hamd if d else ham
    return h(h(q0,q1),q2) if intr else h(h(q2,q1),q0)
def angle_between(a,b):
    na=math.sqrt(sum(x*x for x in a)); nb=math.sqrt(sum(x*x for x in b))
    a=[x/na for x in a]; b=[x/nb for x in b]
    conj=(-a[0],-a[1],-a[2],a[3]); d=hamd(conj,b)
    return 2*math.atan2(math.sqrt(d[0]**2+d[1]**2+d[2]**2), abs(d[3]))
random.seed(2); worst=0
seqs=[(a,b,c) for a in range(3) for b in range(3) for c in range(3) if a!=b and b!=c]
for i in range(30000):
    ax=random.choice(seqs); intr=random.random()<0.5
    ang=[f(random.uniform(-math.pi,math.pi)) for _ in range(3)]
    worst=max(worst, angle_between(e2q(ax,ang,intr), e2q(ax,ang,intr,True)))
print("euler_to_quat worst %.2e"%worst)

# quat_to_euler as the kernel computes it (parts), under the bad driver, against f64.
PI=f(math.pi)
def wrap_parts(n,t):
    m=n-8*math.floor((n+4)*0.125)
    if m==-4 and t<0: m=4
    if m==3 and t>=QH: m=-5
    return from_parts(m,t)
def q2e(ax,intr,q):
    extr=not intr
    i,j,k=(ax[0],ax[1],ax[2]) if extr else (ax[2],ax[1],ax[0])
    sym=i==k
    if sym: k=3-i-j
    sign=float((i-j)*(j-k)*(k-i)//2)
    s=1.0 if sym else sign
    if sym: a,b,c,d=q[3],q[i],q[j],mul(q[k],sign)
    else: a,b,c,d=sub(q[3],q[j]),add(q[i],mul(q[k],sign)),add(q[j],q[3]),sub(mul(q[k],sign),q[i])
    hm=atan2_parts(sqrt_c(add(mul(c,c),mul(d,d))), sqrt_c(add(mul(a,a),mul(b,b))))
    hs=atan2_parts(b,a); hd=atan2_parts(d,c)
    mid=from_parts(2*hm[0],2*hm[1])
    if abs(mid)<=1e-4 or abs(sub(mid,PI))<=1e-4: return None
    sm=(hs[0]+hd[0], add(hs[1],hd[1])); df=(hs[0]-hd[0], sub(hs[1],hd[1]))
    if extr: first=wrap_parts(*df); third=wrap_parts(sm[0]*s, sm[1]*s)
    else: first=wrap_parts(sm[0]*s, sm[1]*s); third=wrap_parts(*df)
    middle=mid if sym else from_parts(2*hm[0]-2, 2*hm[1])
    return first,middle,third
random.seed(3); worst=0
for it in range(40000):
    ax=random.choice(seqs); intr=random.random()<0.5
    g=[random.gauss(0,1) for _ in range(4)]; nn=math.sqrt(sum(x*x for x in g)); q=[f(x/nn) for x in g]
    r=q2e(ax,intr,q)
    if r is None: continue
    back=e2q(ax,r,intr,True)
    worst=max(worst, angle_between(back,q))
print("quat_to_euler worst %.2e"%worst)
