#!/usr/bin/env python3
"""Convert an fdem checkpoint (fdem-checkpoint format 3 or 4) into a Y2D / Y-Geo `.y` input file.

    python3 examples/y2d_input.py CHECKPOINT OUT.y --steps N [--dt DT] [options]

CHECKPOINT is a checkpoint.json (or the directory holding it): a one-line JSON header, then one
JSON payload.  Only `payload['solver']` and `payload['stage_state']['common']['dt']` are read.

Written by the fdem developers for a timing comparison; no code of the peer is used here, only
the input keys that its reader (Yrd.c) understands and the meaning its solver gives them
(Yfd.c, Ycd.c, Yid.c, Ysd.c, Ymd.c of the public Y-Geo derivative,
github.com/msc-acse/acse-9-independent-research-project-mt5918, Y/finalcode/Y2D).

What the `.y` file holds and where each number comes from
---------------------------------------------------------
/YD/YDC  control.  MCSTEP = --steps.  DCSTEC = Δt (default: fdem's Δt of the checkpointed stage,
         stage_state.common.dt).  DCGRAY = -9.81 / mass_scale (fdem's compress stage divides g by
         its uniform mass scale so that weights stay true; the peer gets the same scaled density,
         see D1PERO, so its weights are true too).  DCGRST = DCRMPT = 0 (no gravity settling
         time, no ramp: the prescribed wall velocities act from step 0 at full amplitude).
         ICOUTF = animation output every --icoutf steps (default > MCSTEP, so Yod writes its
         animation file only at step 0, which is not timed); ICSAVF = 0 (Ywd never writes a
         restart file).  ICFMTY = 0 (Coulomb friction), ICIATY = 0.
/YD/YDE  elements.  First the fdem triangles, in fdem's order (element i = fdem triangle i), each
         I2ELTO row = fdem's node triple (counter-clockwise; flipped if fdem's were not).
         I1ELPR = 0 for particle triangles, 1 for wall triangles.  I1ELTY = -1 (not a joint).
         MELEM leaves room for the joints Ymd inserts at step 0 (<= 3 per particle triangle),
         MELNO = 4 (a joint has 4 nodes).  I2ELJP, I1ELCF allocated empty (-1).
         D2ELST: one (unused) state variable per element, needed because Ymd/Yfrd index it.
/YD/YDI  interaction.  MICOUP = --micoup (capacity of the couple list).  DIEZON (buffer) = fdem's
         contact buffer, solver.state.buffer (m): Y2D re-detects when the travel bound
         2·Δt·max|v| summed since the last detection exceeds it, and keeps a couple while the
         centroid distance < r_a + r_b + DIEZON.  DIEDI: Ymd sets it so that step 0 detects.
/YD/YDN  nodes.  MNODIM = 3 (Yod writes three coordinates), NNODIM = 2.  D2NCC = x (current positions, m), D2NCI = x_ref (fdem's reference
         configuration: Y2D's triangle strain is computed from D2NCI to D2NCC, so the
         checkpoint's stress state is kept), D2NVC = v (m/s), D2NFC = 0, D1NMCT allocated (Y2D
         recomputes nodal masses every step from element areas and density).
         I1NOPR = node property (see below), by the body's motion in fdem.
         I1NOBF (boundary flag: Y2D puts a triangle into contact detection if one of its nodes is
         flagged): 1 for every node on the outline of its body's mesh (an edge used by one
         triangle only), 0 inside.  For particles it does not matter: Ymd's joint insertion
         duplicates every node of every particle triangle and flags all copies 1, so every
         particle triangle enters contact detection (this is Y2D's design, not our choice).
         For walls the flag limits detection to the wall triangles that touch the wall's
         outline, as fdem limits it to surface triangles.
/YD/YDP  properties (the same list for elements, joints and nodes, told apart by I1PTYP):
   0  particle triangles  I1PTYP = 1 (YTE2TRIELS).  D1PELA/D1PEMU = fdem's Lamé constants
      (materials[0].lame: fdem's plane-strain values, E = 20 GPa, nu = 0.2 -> lambda = 5.56 GPa,
      mu = 8.33 GPa; Y2D's triangle takes whatever lambda it is given, so passing these gives the
      plane-strain response).  D1PERO = density × mass_scale (uniform mass scaling of fdem's
      compress stage, state.mass_scale = 4; fdem's *selective* mass scaling, extra density on
      the ~2000 stiffest fine triangles, has no equivalent in Y2D short of one property per
      density class, which would multiply Y2D's per-property loops; it is NOT reproduced).
      D1PEKS = eta × sqrt(mass_scale) (fdem scales the viscosity with the time step: eta = 4078
      Pa s becomes 8156 at mass scale 4, keeping every damping ratio).  Y2D's viscous stress is
      D1PEKS · D, the same form as fdem's sigma = eta D.
      D1PEPC (contact normal penalty) = contact.normal_penalty (20 GPa).  Y2D has no separate
      tangential penalty: Yid.c hard-codes penT = 0.1 × the normal penalty (2 GPa here, in
      Y2D's own convention k_t = p L^2); fdem's tangential_penalty = 10 GPa cannot be given.
      D1PEFR = D1PBIF = tan(friction angle) = tan 45° = 1 (friction between triangles of equal /
      of different properties: particle-particle and particle-wall both get 45°, as in fdem).
      I1PEMN = 3: Ymd inserts joint elements between all particle triangles at step 0
      (I1PEJP = 2, the joint property).  I1PEFR = 0 (no element splitting in Yfrd).
   1  wall triangles  I1PTYP = 1, same material, I1PEMN = 0: walls stay one continuous mesh
      (no joints).  Their nodes get a prescribed velocity (property 4/5), so they never deform:
      Y2D still computes their (zero-strain) element forces every step, fdem does not (its
      walls are kinematic) - a small cost that the peer carries and fdem does not.
   2  joints  I1PTYP = 3 (YTE2JOINTS), made unbreakable: tensile strength D1PEFT and cohesion
      D1PCOH = 1e20 Pa, internal friction D1PICF = 0 (so the shear strength stays 1e20), so the
      softening branch is never reached (z = 0) and no joint ever breaks.  Joint penalty D1PEPE
      = --joint-penalty × E (default 10 E = 200 GPa, the ratio of Y2D's own test.y); in the
      elastic range the joint stress is D1PEPE × opening / h.  D1PEGT = D1PEGS = 1 J/m² (unused
      with those strengths).  D1PJRC/D1PJCS/D1PJSL: the roughness data of test.y (read by Yad
      at step 0; only matter for broken joints).
   3  nodes of free bodies: I1PTYP = -1 (YTN2MEC), I1PNFX = I1PNFY = 1 (force-driven).
   4+ nodes of walls: I1PTYP = -1, I1PNFX = I1PNFY = 3 (prescribed velocity) with
      D1PNAX/D1PNAY = the wall's velocity in fdem's stage ("Fixed" -> 0, {"Velocity": [vx, vy]}
      -> vx, vy; the top platen moves at -0.2 m/s in fdem's compress stage, and so it does here).
   Every property gets the identity local base (D1PNXX = D1PNYY = 1, D1PNXY = D1PNYX = 0) and
   no edge loads (D1PNAP = D1PNAT = 0, D1PNAF = 1, D1PNAI = 0).
/YD/YDO  no history output (NOHYS = 0).

Assumptions in short: SI units throughout (m, kg, s, Pa); plane strain through the Lamé
constants; uniform mass scaling 4 and viscosity ×2 as fdem's compress stage, no selective mass
scaling; walls held by prescribed nodal velocities (fixed, top platen -0.2 m/s); unbreakable
joints at 10 E; contact normal penalty 20 GPa, tangential 0.1 × that (Y2D's hard-coded ratio);
friction 45° everywhere.
"""
import argparse
import json
import math
import os
import sys


def load(path):
    if os.path.isdir(path):
        path = os.path.join(path, "checkpoint.json")
    with open(path) as f:
        header = json.loads(f.readline())
        payload = json.loads(f.read())
    return header, payload


def fmt(x):
    return "%.15e" % x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("checkpoint")
    ap.add_argument("out")
    ap.add_argument("--steps", type=int, required=True, help="MCSTEP")
    ap.add_argument("--dt", type=float, default=None, help="time step (default: fdem's)")
    ap.add_argument("--mass-scale", type=float, default=None,
                    help="uniform mass scale (default: the checkpoint's state.mass_scale)")
    ap.add_argument("--joint-penalty", type=float, default=10.0, help="joint penalty / E")
    ap.add_argument("--normal-penalty", type=float, default=20e9, help="contact normal penalty, Pa")
    ap.add_argument("--friction-angle", type=float, default=45.0, help="degrees")
    ap.add_argument("--micoup", type=int, default=1500000, help="couple list capacity")
    ap.add_argument("--icoutf", type=int, default=None, help="output every N steps (default > steps)")
    ap.add_argument("--gravity", type=float, default=-9.81)
    a = ap.parse_args()

    header, p = load(a.checkpoint)
    m = p["solver"]["model"]
    st = p["solver"]["state"]
    dt = a.dt if a.dt is not None else p["stage_state"]["common"]["dt"]
    ms = a.mass_scale if a.mass_scale is not None else st.get("mass_scale", 1.0)
    mat = m["materials"][0]
    lam, mu = mat["lame"]["lambda"], mat["lame"]["mu"]
    E = mu * (3 * lam + 2 * mu) / (lam + mu)  # 2-D (plane-strain) Lamé pair -> Young's modulus
    rho = mat["density"] * ms
    eta = mat["eta"] * math.sqrt(ms)
    buffer = st["buffer"]
    mu_f = math.tan(math.radians(a.friction_angle))

    x, xr, v, tri = m["x"], m["x_ref"], m["v"], m["tri"]
    nn, nt = len(x), len(tri)
    bodies = m["bodies"]
    motions = st["motion"]  # per body, the stage's current motion

    # element property (0 particle, 1 wall) and node property per node
    tprop = [0] * nt
    nprop_node = [3] * nn
    node_props = []  # (vx, vy) of each prescribed-velocity property, from index 4
    n_part_tri = 0
    for bi, b in enumerate(bodies):
        t0, t1 = b["tris"]["start"], b["tris"]["end"]
        n0, n1 = b["nodes"]["start"], b["nodes"]["end"]
        wall = b["kind"] == "Wall"
        if not wall:
            n_part_tri += t1 - t0
        for t in range(t0, t1):
            tprop[t] = 1 if wall else 0
        mo = motions[bi]
        if mo == "Free":
            if wall:
                sys.exit("free wall not supported")
            continue
        if mo == "Fixed":
            vel = (0.0, 0.0)
        elif isinstance(mo, dict) and "Velocity" in mo:
            vel = tuple(mo["Velocity"])
        else:
            sys.exit("motion %r not supported" % (mo,))
        if vel not in node_props:
            node_props.append(vel)
        k = 4 + node_props.index(vel)
        for n in range(n0, n1):
            nprop_node[n] = k

    # orientation: Y2D needs counter-clockwise triangles
    flipped = 0
    topo = []
    for (i, j, k) in tri:
        ar = (xr[j][0] - xr[i][0]) * (xr[k][1] - xr[i][1]) - (xr[j][1] - xr[i][1]) * (xr[k][0] - xr[i][0])
        if ar < 0:
            j, k = k, j
            flipped += 1
        topo.append((i, j, k))

    # boundary flag: nodes on an edge used by one triangle of the body only
    edge_count = {}
    for (i, j, k) in topo:
        for e in ((i, j), (j, k), (k, i)):
            key = (min(e), max(e))
            edge_count[key] = edge_count.get(key, 0) + 1
    nobf = [0] * nn
    for (i, j), c in edge_count.items():
        if c == 1:
            nobf[i] = nobf[j] = 1

    nprop = 4 + len(node_props)
    melem = nt + 3 * n_part_tri + 16
    mnopo = nn + 3 * n_part_tri + 16
    steps = a.steps
    icoutf = a.icoutf if a.icoutf else steps + 10

    out = []
    w = out.append
    w("/* fdem checkpoint %s (fingerprint %s), converted by fdem examples/y2d_input.py */" % (
        os.path.basename(a.checkpoint.rstrip('/')), p.get("fingerprint", "?")))
    w("/YD/YDC/MCSTEP %d" % steps)
    w("/YD/YDC/NCSTEP 0")
    w("/YD/YDC/DCGRAY %s" % fmt(a.gravity / ms))
    w("/YD/YDC/DCSIZC 1.0")
    w("/YD/YDC/DCSIZF 1.0")
    w("/YD/YDC/DCSIZS 1.0")
    w("/YD/YDC/DCSIZV 1.0")
    w("/YD/YDC/DCSIZD 1.0")
    w("/YD/YDC/DCSIZA 1.0")
    w("/YD/YDC/DCSTEC %s" % fmt(dt))
    w("/YD/YDC/DCTIME 0.0")
    w("/YD/YDC/DCRMPT 0.0")
    w("/YD/YDC/DCGRST 0.0")
    w("/YD/YDC/ICOUTF %d" % icoutf)
    w("/YD/YDC/ICOUTI 0")
    w("/YD/YDC/ICSAVF 0")
    w("/YD/YDC/ICOUTP 6")
    w("/YD/YDC/ICFMTY 0")
    w("/YD/YDC/ICIATY 0")
    # elements
    w("/YD/YDE/MELEM %d" % melem)
    w("/YD/YDE/NELEM %d" % nt)
    w("/YD/YDE/MELST 1")
    w("/YD/YDE/NELST 1")
    w("/YD/YDE/MELNO 4")
    w("/YD/YDE/NELNO 3")
    w("/YD/YDE/D2ELST 21 1 0")
    w("/YD/YDE/I1ELCF 0")
    w("/YD/YDE/I1ELTY 0")
    w("/YD/YDE/I1ELPR %d" % nt)
    w("\n".join(" ".join(str(q) for q in tprop[i:i + 20]) for i in range(0, nt, 20)))
    w("/YD/YDE/I2ELTO 21 3 %d" % nt)
    w("\n".join("%d %d %d" % t for t in topo))
    w("/YD/YDE/I2ELJP 21 3 0")
    # interaction
    w("/YD/YDI/MICOUP %d" % a.micoup)
    w("/YD/YDI/NICOUP 0")
    w("/YD/YDI/IIECFF -2")
    w("/YD/YDI/DIEDI %s" % fmt(2 * buffer))
    w("/YD/YDI/DIEZON %s" % fmt(buffer))
    w("/YD/YDI/D1IESL 0")
    w("/YD/YDI/I1IECN 0")
    w("/YD/YDI/I1IECT 0")
    # nodes
    w("/YD/YDN/MNODIM 3")  # Yod writes 3 coordinates per node
    w("/YD/YDN/NNODIM 2")
    w("/YD/YDN/MNOPO %d" % mnopo)
    w("/YD/YDN/NNOPO %d" % nn)
    for key, arr in (("D2NCC", x), ("D2NCI", xr), ("D2NVC", v)):
        w("/YD/YDN/%s 21 2 %d" % (key, nn))
        w("\n".join("%s %s" % (fmt(q[0]), fmt(q[1])) for q in arr))
    w("/YD/YDN/D2NFC 21 2 0")
    w("/YD/YDN/D1NMCT 0")
    w("/YD/YDN/I1NOBF %d" % nn)
    w("\n".join(" ".join(str(q) for q in nobf[i:i + 40]) for i in range(0, nn, 40)))
    w("/YD/YDN/I1NOPR %d" % nn)
    w("\n".join(" ".join(str(q) for q in nprop_node[i:i + 40]) for i in range(0, nn, 40)))

    # properties: 0 particle tri, 1 wall tri, 2 joint, 3 free nodes, 4.. wall nodes
    P = {}
    def put(key, vals):
        P[key] = vals
    big = 1e20
    zeros = [0.0] * nprop
    put("D1PELA", [lam, lam] + [0.0] * (nprop - 2))
    put("D1PEMU", [mu, mu] + [0.0] * (nprop - 2))
    put("D1PERO", [rho, rho] + [0.0] * (nprop - 2))
    put("D1PEKS", [eta, eta] + [0.0] * (nprop - 2))
    put("D1PEPC", [a.normal_penalty, a.normal_penalty] + [0.0] * (nprop - 2))
    put("D1PEFR", [mu_f, mu_f, mu_f] + [0.0] * (nprop - 3))
    put("D1PBIF", [mu_f, mu_f, mu_f] + [0.0] * (nprop - 3))
    put("D1PEPE", [0.0, 0.0, a.joint_penalty * E] + [0.0] * (nprop - 3))
    put("D1PEFT", [0.0, 0.0, big] + [0.0] * (nprop - 3))
    put("D1PCOH", [big, big, big] + [0.0] * (nprop - 3))  # d2elfs is initialised from it per element
    put("D1PICF", zeros)
    put("D1PEGT", [1.0, 1.0, 1.0] + [0.0] * (nprop - 3))
    put("D1PEGS", [1.0, 1.0, 1.0] + [0.0] * (nprop - 3))
    put("D1PEPF", zeros)
    put("D1PSEM", zeros)
    put("D1PJRC", [15.0, 15.0, 15.0] + [0.0] * (nprop - 3))
    put("D1PJCS", [120.0, 120.0, 120.0] + [0.0] * (nprop - 3))
    put("D1PJSL", [0.2, 0.2, 0.2] + [0.0] * (nprop - 3))
    put("D1PNAP", zeros)
    put("D1PNAT", zeros)
    put("D1PNAF", [1.0] * nprop)
    put("D1PNAI", zeros)
    put("D1PNAX", [0.0] * 4 + [q[0] for q in node_props])
    put("D1PNAY", [0.0] * 4 + [q[1] for q in node_props])
    put("D1PNXX", [1.0] * nprop)
    put("D1PNXY", zeros)
    put("D1PNYX", zeros)
    put("D1PNYY", [1.0] * nprop)
    ints = {
        "I1PTYP": [1, 1, 3, -1] + [-1] * len(node_props),
        "I1PEMN": [3, 0, 0, 0] + [0] * len(node_props),
        "I1PEJP": [2, -1, 0, 0] + [0] * len(node_props),
        "I1PEFR": [0] * nprop,
        "I1PEMB": [0] * nprop,
        "I1PSDE": [0] * nprop,
        "I1PNFX": [0, 0, 0, 1] + [3] * len(node_props),
        "I1PNFY": [0, 0, 0, 1] + [3] * len(node_props),
    }
    w("/YD/YDP/MPROP %d" % nprop)
    w("/YD/YDP/NPROP %d" % nprop)
    for key, vals in P.items():
        w("/YD/YDP/%s %d" % (key, nprop))
        w(" ".join(fmt(q) for q in vals))
    for key, vals in ints.items():
        w("/YD/YDP/%s %d" % (key, nprop))
        w(" ".join(str(q) for q in vals))
    w("/YD/YDO/MOHYS 0")
    w("/YD/YDO/NOHYS 0")
    w("$YDOIT")
    w("$YSTOP")
    with open(a.out, "w") as f:
        f.write("\n".join(out) + "\n")
    info = dict(nodes=nn, triangles=nt, particle_triangles=n_part_tri, wall_triangles=nt - n_part_tri,
                flipped=flipped, boundary_nodes=sum(nobf), melem=melem, mnopo=mnopo, dt=dt,
                mass_scale=ms, rho=rho, eta=eta, E=E, lam=lam, mu=mu, buffer=buffer,
                joint_penalty=a.joint_penalty * E, wall_velocities=node_props, steps=steps)
    print(json.dumps(info))


if __name__ == "__main__":
    main()
