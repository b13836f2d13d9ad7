#!/usr/bin/env python3
# Turns a corrected CARMEN log (FLASER poses are the corrected trajectory, e.g.
# ../shared/data/laser/corrected/intel-corrected.log.gz after gunzip) into a
# raw-like test case for `omnimerge eval relations`:
#   - out_noisy.clf: the same scans, FLASER odometry = the corrected path with
#     seeded noise on every step (1 sigma: 5 % of the step forward, 2 %
#     sideways, 10 % of the turn, plus 1 cm, 0.5 cm and 0.01 rad), ODOM lines
#     dropped;
#   - out.relations: relations of the corrected poses, every consecutive scan
#     pair first, then loop pairs (at least 100 scans apart, within 2 m and
#     0.8 rad; every 5th scan, every 7th partner).
#   optional biases (systematic odometry error, as real wheels have): every
#   step's translation multiplied by trans_scale and its turn by rot_scale;
#   optional noise_scale multiplies the three noise sigmas (the stress inputs
#   of docs/slam.md use 2 and 3).
# usage: carmen_corrected_relations.py in.clf out_noisy.clf out.relations seed [trans_scale rot_scale [noise_scale]]
import sys, math, random
inp, outp, relp, seed = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
trans_scale = float(sys.argv[5]) if len(sys.argv) > 5 else 1.0
rot_scale = float(sys.argv[6]) if len(sys.argv) > 6 else 1.0
K = float(sys.argv[7]) if len(sys.argv) > 7 else 1.0
rng = random.Random(seed)
def norm(a): return (a+math.pi)%(2*math.pi)-math.pi
def between(a,b):
    c,s=math.cos(a[2]),math.sin(a[2]); dx,dy=b[0]-a[0],b[1]-a[1]
    return (c*dx+s*dy,-s*dx+c*dy,norm(b[2]-a[2]))
def compose(a,u):
    c,s=math.cos(a[2]),math.sin(a[2]); return (a[0]+c*u[0]-s*u[1], a[1]+s*u[0]+c*u[1], norm(a[2]+u[2]))
lines=open(inp).read().split('\n'); poses=[]; out=[]; prev=None; noisy=None
for l in lines:
    f=l.split()
    if f and f[0]=='FLASER':
        n=int(f[1]); p=tuple(map(float,f[n+2:n+5])); t=float(f[n+8]); poses.append((t,p))
        if prev is None: noisy=p
        else:
            u=between(prev,p); d=math.hypot(u[0],u[1])
            # 5 % of the distance and 10 % of the turn (1 sigma), plus 1 cm / 0.5 deg
            u=(trans_scale*u[0]+rng.gauss(0,K*(0.05*d+0.01)), trans_scale*u[1]+rng.gauss(0,K*(0.02*d+0.005)), rot_scale*u[2]+rng.gauss(0,K*(0.1*abs(u[2])+0.01)))
            noisy=compose(noisy,u)
        prev=p
        f[n+2:n+5]=['%.6f'%v for v in noisy]; f[n+5:n+8]=['%.6f'%v for v in noisy]
        out.append(' '.join(f))
    elif f and f[0]=='ODOM': continue
    else: out.append(l)
open(outp,'w').write('\n'.join(out)+'\n')
rel=[]
for i in range(1,len(poses)): rel.append((poses[i-1],poses[i]))
for i in range(len(poses)):
    for j in range(i+100,len(poses),7):
        a,b=poses[i][1],poses[j][1]
        if math.hypot(a[0]-b[0],a[1]-b[1])<2 and abs(norm(a[2]-b[2]))<0.8 and i%5==0: rel.append((poses[i],poses[j]))
with open(relp,'w') as f:
    for (t1,a),(t2,b) in rel:
        d=between(a,b); f.write('%.6f %.6f %.6f %.6f 0 0 0 %.6f\n'%(t1,t2,d[0],d[1],d[2]))
print(len(poses),'scans',len(rel),'relations')
