# SPDX-License-Identifier: MIT
# The cross-check scene of issue 9 in Yade 2023.02 (Debian's `yade`), built from scene.py so that
# winnow runs the same geometry, materials, dissipation and sequence.
#
#   yade -j1 -n -x yade_separation.py STRAWS SEED OUT.csv [DT]
#
# writes OUT.csv (t_s,S every SAMPLE after release), OUT.straw.csv (straws that passed: time
# since release, nodes below the grating) and OUT.json (what compare.py reads: counts, bed at
# release, settling, passages, wall time), and prints the same summary.
#
# How the scene is held to winnow's model (each choice checked in yade_checks.py):
# * Box frame. winnow integrates in the frame of the box, where its vertical motion z(t) is the
#   inertial force -m z''(t) on every body and the local damping acts on velocities relative to
#   the box. Here the box stands still and gravity is set every step to (0, 0, -g - z''(t))
#   (a PyRunner before NewtonIntegrator), with NewtonIntegrator(dampGravity=False): the contact and
#   bond forces are damped against the velocity relative to the box, gravity and the inertial force
#   are not, which is winnow's DampingSettings scheme. Yade takes the sign of the damping at the
#   predicted mid-step velocity v + a dt/2 (explicit); winnow takes it implicitly at the next half
#   step, with sign(0) = [-1, 1] so that a resting body does not chatter. That difference remains.
# * Linear contacts, one k_n for every pair. Ip2_FrictMat_FrictMat_FrictPhys sets k_n as the
#   harmonic mean of E_i D_i (D the radius the geometry gives each body) and k_s as that of
#   nu_i E_i D_i, so E_i = KN / R_i and nu_i = KT_RATIO on every material give k_n = KN and
#   k_s = KT_RATIO KN on every pair (printed at the first step). Friction is min(material, material).
# * Straw = GridNodes + GridConnections (Effeindzourou et al. 2016). Node masses are winnow's lumped
#   masses (ML l inside, ML l / 2 at the ends). The node-node bonds get the tube's beam stiffnesses:
#   k_n = E_e A / l, k_s = 12 E_b I / l^3, k_r = E_b I / l, k_tw = G 2I / l: with the contact point
#   at mid-bond this is the Euler-Bernoulli element, so the chain has winnow's E_b I (checked on a
#   cantilever, yade_checks.py). Grid nodes rotate, winnow's nodes do not: each node gets the
#   rotary inertia of its piece of tube (transverse: m (l_n^2/12 + (R^2 + Ri^2)/4)), isotropic,
#   which also sets how freely a straw rolls about its own axis (winnow: not at all).
# * Grating: winnow's bars have a square section of width w; here they are fixed GridConnections of
#   diameter w, axis at z = -w/2, so the tops are at z = 0 and the clear opening between bars is the
#   same aperture. Crossing bars both push a body sitting on the crossing (winnow pushes once).
# * Walls: PFacets whose inner faces are the box sides (winnow: planes). Straw meets them at its
#   nodes (Ig2_GridConnection_PFacet_ScGeom), winnow at the segment's closest point.
# * Sequence as winnow's run_experiment: lay the straw (winnow's layered random sequential
#   adsorption, ported below with Python's generator), settle with the box still until the kinetic
#   energy per straw node is below SETTLE_KE (checked every SAMPLE, capped at SETTLE_CAP), agitate
#   AGITATION seconds (ramp included), release KERNELS kernels at rest in the world (velocity -v_box
#   in the box frame) on a jittered lattice just above the highest straw point, record S(t).
#   A kernel has passed when its centre is below -r, a straw when all its nodes are below 0 (bar
#   tops); both are counted at the end of each sample interval, as winnow's S(t) is sampled.
import json
import math
import os
import random
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])) if sys.argv and sys.argv[0] else '.')
import scene as sc  # noqa: E402
from yade.gridpfacet import gridNode, gridConnection, pfacet  # noqa: E402

args = sys.argv[1:]
if len(args) < 3:
    sys.exit('usage: yade -j1 -n -x yade_separation.py STRAWS SEED OUT.csv [DT]')
NSTRAW, SEED, OUT = int(args[0]), int(args[1]), args[2]
DT = float(args[3]) if len(args) > 3 else 1.0e-5
rng = random.Random(SEED)
# shorter runs for trying the script out (the figures use scene.py's values)
sc.DURATION = float(os.environ.get('CROSSCHECK_DURATION', sc.DURATION))
sc.AGITATION = float(os.environ.get('CROSSCHECK_AGITATION', sc.AGITATION))
# Diagnostic: scales the grid nodes' rotary inertia (large: a straw that hardly rolls about its
# axis, closer to winnow's nodes, which do not rotate; it also slows the straw's tumbling).
INERTIA_FACTOR = float(os.environ.get('CROSSCHECK_NODE_INERTIA_FACTOR', '1'))
# Diagnostic: kernels meet flat bar tops (a PFacet strip of the bar's width on each bar, top at
# z = 0, as winnow's square bars) instead of the round bars, which straw still meets (straw meets
# PFacets at its nodes only). Masks: straw 1|8, kernels 4|8, round bars 1|16, strips 2|4, walls 7,
# avoidSelfInteractionMask 2|16 (bars among themselves, strips among themselves, bars and strips
# never meet: fixed pairs cost steps and do nothing).
FLAT_TOPS = os.environ.get('CROSSCHECK_FLAT_BAR_TOPS', '0') == '1'
STRAW_MASK, KERNEL_MASK, WALL_MASK, BAR_MASK, AVOID_MASK = (9, 12, 7, 17, 18) if FLAT_TOPS else (1, 1, 3, 3, 2)
G = 9.81
RW = 0.0002                      # PFacet wall half-thickness (its node/edge radius)
L, H = sc.BOX_L, sc.BOX_H
R, RI = sc.STRAW_R, sc.STRAW_R - sc.STRAW_WALL
NSEG = sc.STRAW_SEGMENTS
LSEG = sc.STRAW_L / NSEG
AREA = math.pi * (R * R - RI * RI)
I_B = math.pi / 4.0 * (R ** 4 - RI ** 4)
G_SHEAR = sc.STRAW_G   # torsion of the bonds, as winnow's straw torsion: isotropic, nu = 0.3
NODE_M = sc.STRAW_ML * LSEG
RG = sc.GRAIN_R

# ---- materials: E = KN / R so that every pair's k_n is KN ----------------------------------------
f = sc.FRICTION
mu_grain, mu_straw, mu_steel = f['grain_grain'], f['straw_straw'], f['straw_steel']
assert f['grain_straw'] == min(mu_grain, mu_straw) and f['grain_steel'] == min(mu_grain, mu_steel)
assert f['straw_steel'] == min(mu_straw, mu_steel)
nu = sc.KT_RATIO
O.materials.append(FrictMat(young=sc.KN / RG, poisson=nu, density=sc.GRAIN_M / (4.0 / 3.0 * math.pi * RG ** 3),
                            frictionAngle=math.atan(mu_grain), label='grain'))
O.materials.append(FrictMat(young=sc.KN / R, poisson=nu, density=0.0, frictionAngle=math.atan(mu_straw), label='strawSurf'))
# Node material: the bonds (stiffnesses overwritten below) and the node-PFacet (straw-wall) contacts.
O.materials.append(CohFrictMat(young=sc.KN / R, poisson=nu, density=0.0, frictionAngle=math.atan(mu_straw),
                               normalCohesion=1e100, shearCohesion=1e100, momentRotationLaw=True, label='strawNode'))
O.materials.append(FrictMat(young=sc.KN / (0.5 * sc.BAR_W), poisson=nu, density=1000, frictionAngle=math.atan(mu_steel), label='bar'))
O.materials.append(FrictMat(young=sc.KN / RW, poisson=nu, density=1000, frictionAngle=math.atan(mu_steel), label='wall'))
O.materials.append(CohFrictMat(young=sc.KN / RW, poisson=nu, density=1000, frictionAngle=math.atan(mu_steel),
                               normalCohesion=1e100, shearCohesion=1e100, momentRotationLaw=False, label='fixedNode'))

gravity_runner = PyRunner(iterPeriod=1, command='set_gravity()', label='gravity_runner')
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_GridConnection_Aabb(), Bo1_PFacet_Aabb()],
                          verletDist=0.0004, avoidSelfInteractionMask=AVOID_MASK, label='collider'),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(), Ig2_GridNode_GridNode_GridNodeGeom6D(),
         Ig2_Sphere_GridConnection_ScGridCoGeom(), Ig2_GridConnection_GridConnection_GridCoGridCoGeom(),
         Ig2_Sphere_PFacet_ScGridCoGeom(), Ig2_GridConnection_PFacet_ScGeom()],
        [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False),
         Ip2_FrictMat_FrictMat_FrictPhys()],
        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(), Law2_ScGeom_FrictPhys_CundallStrack(),
         Law2_ScGridCoGeom_FrictPhys_CundallStrack(), Law2_GridCoGridCoGeom_FrictPhys_CundallStrack()]),
    gravity_runner,
    GlobalStiffnessTimeStepper(timestepSafetyCoefficient=1.0, timeStepUpdateInterval=1, active=False, label='timestepper'),
    NewtonIntegrator(damping=sc.LAMBDA, dampGravity=False, gravity=(0, 0, -G), label='newton'),
]

# ---- walls: four PFacet rectangles, inner faces at x = 0, L and y = 0, L ---------------------------
ZB = -0.02
corner = [(x, y, z) for z in (ZB, H) for y in (-RW, L + RW) for x in (-RW, L + RW)]
wall_nodes = [O.bodies.append(gridNode(p, RW, fixed=True, material='fixedNode')) for p in corner]
faces = [(0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
edges = set()
for q in faces:
    for e in ((q[0], q[1]), (q[1], q[2]), (q[2], q[3]), (q[3], q[0]), (q[0], q[2])):
        edges.add(tuple(sorted(e)))
for i, j in sorted(edges):
    O.bodies.append(gridConnection(wall_nodes[i], wall_nodes[j], RW, material='wall', mask=WALL_MASK))
for q in faces:
    for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3])):
        O.bodies.append(pfacet(wall_nodes[t[0]], wall_nodes[t[1]], wall_nodes[t[2]], material='wall', mask=WALL_MASK))

# ---- grating: bars along x at y = k p and along y at x = k p, k = 0..floor(L / p) ----------------
kmax = int(math.floor(L / sc.PITCH + 1e-9))
rb = 0.5 * sc.BAR_W
for k in range(kmax + 1):
    u = k * sc.PITCH
    for a, b in (((0.0, u), (L, u)), ((u, 0.0), (u, L))):
        n0 = O.bodies.append(gridNode((a[0], a[1], -rb), rb, fixed=True, material='fixedNode'))
        n1 = O.bodies.append(gridNode((b[0], b[1], -rb), rb, fixed=True, material='fixedNode'))
        O.bodies.append(gridConnection(n0, n1, rb, material='bar', mask=BAR_MASK))
        if FLAT_TOPS:
            along = 0 if a[1] == b[1] else 1          # bar along x (0) or y (1)
            c = []
            for p in (a, b):
                for side in (-1, 1):
                    q = [p[0], p[1], -RW]
                    q[1 - along] += side * (rb - RW)
                    c.append(O.bodies.append(gridNode(tuple(q), RW, fixed=True, material='fixedNode')))
            for i, j in ((0, 1), (2, 3), (0, 2), (1, 3), (1, 2)):
                O.bodies.append(gridConnection(c[i], c[j], RW, material='wall', mask=6))
            O.bodies.append(pfacet(c[0], c[1], c[2], material='wall', mask=6))
            O.bodies.append(pfacet(c[1], c[3], c[2], material='wall', mask=6))


# ---- straw fill: winnow's layered_fill (experiment/src/scene.cpp), layer by layer -----------
def seg_dist2(p0, p1, q0, q1):
    d1 = [p1[i] - p0[i] for i in range(3)]
    d2 = [q1[i] - q0[i] for i in range(3)]
    r = [p0[i] - q0[i] for i in range(3)]
    dot = lambda u, v: u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    a, e, ff, c, b = dot(d1, d1), dot(d2, d2), dot(d2, r), dot(d1, r), dot(d1, d2)
    den = a * e - b * b
    s = min(1.0, max(0.0, (b * ff - c * e) / den)) if den > 1e-30 else 0.0
    t = (b * s + ff) / e
    if t < 0.0:
        t, s = 0.0, min(1.0, max(0.0, -c / a))
    elif t > 1.0:
        t, s = 1.0, min(1.0, max(0.0, (b - c) / a))
    w = [p0[i] + s * d1[i] - q0[i] - t * d2[i] for i in range(3)]
    return dot(w, w)


def fill_straws(count):
    spacing = 1.1 * 2.0 * R
    margin = R * 1.05
    half = 0.5 * sc.STRAW_L
    max_tilt = math.asin(min(1.0, 0.5 * (spacing - 2.0 * R) / half))
    min_gap2 = (2.0 * R * 1.02) ** 2
    placed, layer, previous = [], [], []
    z, failures = R * 1.05, 0
    while len(placed) < count:
        az = 2.0 * math.pi * rng.random()
        tilt = max_tilt * (2.0 * rng.random() - 1.0)
        d = (math.cos(az) * math.cos(tilt), math.sin(az) * math.cos(tilt), math.sin(tilt))
        ex, ey = abs(d[0]) * half + margin, abs(d[1]) * half + margin
        ok = False
        if 2 * ex < L and 2 * ey < L:
            c = (ex + (L - 2 * ex) * rng.random(), ey + (L - 2 * ey) * rng.random(), z)
            a = tuple(c[i] - half * d[i] for i in range(3))
            b = tuple(c[i] + half * d[i] for i in range(3))
            if all(seg_dist2(a, b, o[0], o[1]) > min_gap2 for o in layer + previous):
                layer.append((a, b))
                placed.append((a, d))
                ok, failures = True, 0
        if not ok:
            failures += 1
            if failures > 200:
                previous, layer, z, failures = layer, [], z + spacing, 0
    return placed


straws = []          # list of (node ids, connection ids)
for a, d in fill_straws(NSTRAW):
    ids = [O.bodies.append(gridNode(tuple(a[i] + n * LSEG * d[i] for i in range(3)), R, material='strawNode'))
           for n in range(NSEG + 1)]
    cons = [O.bodies.append(gridConnection(i0, i1, R, material='strawSurf', mask=STRAW_MASK)) for i0, i1 in zip(ids[:-1], ids[1:])]
    for k, i in enumerate(ids):
        end = k == 0 or k == NSEG
        m = NODE_M * (0.5 if end else 1.0)
        ln = LSEG * (0.5 if end else 1.0)       # length of tube the node stands for
        inertia = INERTIA_FACTOR * m * (ln * ln / 12.0 + (R * R + RI * RI) / 4.0)
        O.bodies[i].state.mass = m
        O.bodies[i].state.inertia = Vector3(inertia, inertia, inertia)
    straws.append((ids, cons))
straw_nodes = [i for ids, _ in straws for i in ids]


def set_bonds():
    """The tube's beam stiffnesses on every node-node bond (after the first step made them)."""
    n = 0
    for ids, _ in straws:
        for i0, i1 in zip(ids[:-1], ids[1:]):
            p = O.interactions[i0, i1].phys
            p.kn = sc.STRAW_EE * AREA / LSEG
            p.ks = 12.0 * sc.STRAW_EB * I_B / LSEG ** 3
            p.kr = sc.STRAW_EB * I_B / LSEG
            p.ktw = G_SHEAR * 2.0 * I_B / LSEG
            n += 1
    return n


# ---- box motion as gravity in the box frame ---------------------------------------------------
agitation_t0 = None          # O.time when agitation starts; None while the box is still


def set_gravity():
    a = 0.0
    if agitation_t0 is not None:
        a = sc.box_motion(O.time - agitation_t0)[2]
    newton.gravity = Vector3(0, 0, -G - a)


def box_velocity():
    return sc.box_motion(O.time - agitation_t0)[1] if agitation_t0 is not None else 0.0


# ---- bookkeeping -------------------------------------------------------------------------------
kernels = []                 # ids of kernels still in the box
passed_straws = []           # (t since release, nodes below 0)
straw_alive = [True] * len(straws)
release_time = None


def check_straw_passage():
    for k, (ids, cons) in enumerate(straws):
        if straw_alive[k] and all(O.bodies[i].state.pos[2] < 0.0 for i in ids):
            straw_alive[k] = False
            passed_straws.append({'t_abs': O.time, 'phase': 'separating' if release_time is not None else 'before release'})
            for i in cons + ids:
                O.bodies.erase(i)


def node_ke_per_body():
    alive = [i for k, (ids, _) in enumerate(straws) if straw_alive[k] for i in ids]
    if not alive:
        return 0.0
    return sum(0.5 * O.bodies[i].state.mass * O.bodies[i].state.vel.squaredNorm() for i in alive) / len(alive)


def bed_height():
    """winnow's bed_state height: mass-weighted 95 % quantile of the node heights, plus R."""
    nodes = sorted((O.bodies[i].state.pos[2], O.bodies[i].state.mass)
                   for k, (ids, _) in enumerate(straws) if straw_alive[k] for i in ids)
    if not nodes:
        return 0.0
    total, acc = sum(m for _, m in nodes), 0.0
    for z, m in nodes:
        acc += m
        if acc >= 0.95 * total * (1 - 1e-12):
            return z + R
    return nodes[-1][0] + R


steps_per_sample = int(round(sc.SAMPLE / DT))
O.dt = sc.SAMPLE / steps_per_sample
wall0 = time.time()

# first step: bonds are made (setCohesionNow); then give them the tube's stiffnesses
O.step()
nbonds = set_bonds()
pairs = {}
for i in O.interactions:
    if i.isReal and type(i.phys).__name__ == 'FrictPhys':
        pairs.setdefault(type(O.bodies[i.id1].shape).__name__ + '-' + type(O.bodies[i.id2].shape).__name__,
                         (i.phys.kn, i.phys.ks))
print('bonds=%d  first-step contact stiffnesses (kn, ks): %s' % (nbonds, pairs))

# settle, box still
settle_samples = int(round(sc.SETTLE_CAP / sc.SAMPLE))
at_rest = False
for s in range(settle_samples):
    O.run(steps_per_sample - (1 if s == 0 else 0), True)
    check_straw_passage()
    ke = node_ke_per_body()
    if math.isnan(ke):
        sys.exit('yade_separation.py: NaN velocity while settling at t = %.3f s (unstable: lower DT)' % O.time)
    if ke < sc.SETTLE_KE:
        at_rest = True
        break
settle_s, settle_ke = O.time, node_ke_per_body()
# Yade's own estimate of the critical step on the settled bed (one extra step, then dt is reset)
timestepper.active = True
O.step()
dt_critical = O.dt
timestepper.active = False
O.dt = sc.SAMPLE / steps_per_sample
print('settled: t=%.3f s  KE/node=%.3g J  at_rest=%s  GlobalStiffnessTimeStepper critical dt=%.3g s (used %.3g s)'
      % (settle_s, settle_ke, at_rest, dt_critical, O.dt))
sys.stdout.flush()

# agitate
agitation_t0 = O.time
agitation_trace = []         # (time since agitation start, bed height) every sample
for s in range(int(round(sc.AGITATION / sc.SAMPLE))):
    O.run(steps_per_sample, True)
    check_straw_passage()
    agitation_trace.append((round(O.time - agitation_t0, 6), bed_height()))

# release the kernels: winnow's grain_layer (experiment/src/scene.cpp), at rest in the world
release_time = O.time
alive_nodes = [i for k, (ids, _) in enumerate(straws) if straw_alive[k] for i in ids]
zs = [O.bodies[i].state.pos[2] for i in alive_nodes]
top = max(zs) + R if zs else 0.0
heights = sorted(zs)
# bed figures as winnow's bed_state: mass-weighted z95 + R (masses: half at the ends)
masses = [O.bodies[i].state.mass for i in alive_nodes]
order = sorted(range(len(zs)), key=lambda j: zs[j])
tot, acc, z95 = sum(masses), 0.0, heights[-1] if heights else 0.0
for j in order:
    acc += masses[j]
    if acc >= 0.95 * tot * (1 - 1e-12):
        z95 = zs[j]
        break
cos_sum, nsegs = 0.0, 0
for k, (ids, _) in enumerate(straws):
    if not straw_alive[k]:
        continue
    for i0, i1 in zip(ids[:-1], ids[1:]):
        dv = O.bodies[i1].state.pos - O.bodies[i0].state.pos
        cos_sum += abs(dv[2]) / dv.norm()
        nsegs += 1
bed = {'height_m': z95 + R, 'mean_abs_cos_vertical': cos_sum / max(1, nsegs), 'top_m': top}

pitch = 2.0 * RG * 1.15
nx = max(1, int((L - 2 * RG) / pitch))
x0 = (L - (nx - 1) * pitch) / 2.0
jitter = 0.5 * (pitch - 2.0 * RG)
vbox = box_velocity()
cells = list(range(nx * nx))
level = 0
while len(kernels) < sc.KERNELS:
    rng.shuffle(cells)
    for c in cells:
        if len(kernels) >= sc.KERNELS:
            break
        p = (x0 + (c % nx) * pitch + jitter * rng.uniform(-1, 1), x0 + (c // nx) * pitch + jitter * rng.uniform(-1, 1),
             top + RG * 1.1 + level * pitch)
        b = sphere(p, RG, material='grain', mask=KERNEL_MASK)
        b.state.vel = Vector3(0, 0, -vbox)
        kernels.append(O.bodies.append(b))
    level += 1
released_mass = sum(O.bodies[i].state.mass for i in kernels)
print('released %d kernels (%.4g kg) at t=%.3f s above z=%.4f m (bed height %.4f m), box velocity %.3f m/s'
      % (len(kernels), released_mass, release_time, top, bed['height_m'], vbox))

# separate
passed_mass = 0.0
curve = [(0.0, 0.0)]
nsamples = int(round(sc.DURATION / sc.SAMPLE))
for s in range(1, nsamples + 1):
    O.run(steps_per_sample, True)
    keep = []
    for i in kernels:
        b = O.bodies[i]
        if b.state.pos[2] < -RG:
            passed_mass += b.state.mass
            O.bodies.erase(i)
        else:
            keep.append(i)
    kernels = keep
    check_straw_passage()
    if any(math.isnan(O.bodies[i].state.pos[2]) for i in kernels):
        sys.exit('yade_separation.py: NaN position at t = %.3f s (unstable: lower DT)' % (s * sc.SAMPLE))
    S = passed_mass / released_mass
    curve.append((s * sc.SAMPLE, S))
    if s % 50 == 0:
        print('  t=%.2f S=%.3f  straws passed=%d  wall=%.0f s' % (s * sc.SAMPLE, S, len(passed_straws), time.time() - wall0))
        sys.stdout.flush()
    if S >= sc.STOP_FRACTION:
        break

wall = time.time() - wall0
with open(OUT, 'w') as fo:
    fo.write('t_s,S\n')
    for t, S in curve:
        fo.write('%.4f,%.6f\n' % (t, S))
base = OUT[:-4] if OUT.endswith('.csv') else OUT
with open(base + '.straw.csv', 'w') as fo:
    fo.write('t_s,phase\n')
    for p in passed_straws:
        fo.write('%.4f,%s\n' % (p['t_abs'] - release_time, p['phase']))
summary = {'code': 'yade', 'straws': len(straws), 'seed': SEED, 'kernels': sc.KERNELS, 'dt_s': O.dt,
           'settle_s': settle_s, 'settle_capped': not at_rest, 'settle_kinetic_energy_per_body_j': settle_ke,
           'bed_height_m': bed['height_m'], 'bed_mean_abs_cos_vertical': bed['mean_abs_cos_vertical'],
           'straws_passed': len(passed_straws), 'straws_passed_before_release':
           sum(1 for p in passed_straws if p['phase'] != 'separating'),
           'S_end': curve[-1][1], 'wall_s': wall, 'steps': O.iter, 'dt_critical_settled_s': dt_critical,
           'node_inertia_factor': INERTIA_FACTOR, 'flat_bar_tops': FLAT_TOPS, 'agitation_bed_height_m': agitation_trace}
with open(base + '.json', 'w') as fo:
    json.dump(summary, fo)
print('RESULT ' + json.dumps(summary))
