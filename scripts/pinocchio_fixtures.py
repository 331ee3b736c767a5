#!/usr/bin/env python3
"""Reference dynamics of URDF robots, computed once by Pinocchio.

Writes tests/fixtures/pinocchio/{ur5,panda,mixed}.json from the URDF files in
tests/fixtures/urdf/. Run by hand, never by the tests (they need neither
Python nor the network):

    pip install pin==4.1.0            # Pinocchio 4.1.0 and its numpy
    python3 scripts/pinocchio_fixtures.py

Each robot is loaded with a fixed base and without meshes. Every joint not on
the serial chain from the root to the tip link is locked at Pinocchio's
neutral configuration (q = 0 for revolute and prismatic joints) with
buildReducedModel. For NSTATES states drawn from numpy.random.default_rng(SEED)
(a fresh generator per robot; q for all states first, then qd, then qdd, each
an array of shape (NSTATES, n)), it records M, C, nle, G, tau, the tip frame's
placement in the world and its linear-velocity Jacobian.

The output is deterministic: sorted keys, fixed layout, floats as Python's
shortest round-trip repr. Re-running reproduces the files byte for byte.
"""

import hashlib
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

SEED = 2026
NSTATES = 50
SCRIPT = "scripts/pinocchio_fixtures.py"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
URDF_DIR = os.path.join("tests", "fixtures", "urdf")
OUT_DIR = os.path.join("tests", "fixtures", "pinocchio")

ROBOTS = [
    # (output name, URDF file, tip link candidates: the first one present wins)
    ("ur5", "ur5_robot.urdf", ["tool0", "ee_link"]),
    ("panda", "panda.urdf", ["panda_hand"]),
    ("mixed", "mixed.urdf", ["tool_tip"]),
]

NOTES = {
    "ur5": "No joint locked: the UR5 is a serial chain. tool0 and ee_link are "
    "massless frames on fixed joints after wrist_3_joint; world, base_link and "
    "base are welded to the world.",
    "panda": "Locked at q = 0 (Pinocchio's neutral): panda_finger_joint1 and "
    "panda_finger_joint2 (the URDF's <mimic> on finger 2 is ignored, as "
    "buildModelFromUrdf does by default). Tip panda_hand, not panda_link8: the "
    "hand frame is turned by -pi/4 about z from panda_link8, and the hand's and "
    "locked fingers' inertia ride on panda_joint7.",
    "mixed": "Locked at q = 0 (Pinocchio's neutral): camera_pan, "
    "finger_left_joint, finger_right_joint. Their links' inertia ride on the "
    "chain links they hang from (link2 and link5).",
}


# --------------------------------------------------------------------------
# URDF facts, read directly (kinds, limits and axes as written in the file)


def urdf_joints(path):
    root = ET.parse(path).getroot()
    out = {}
    for j in root.findall("joint"):
        axis = j.find("axis")
        lim = j.find("limit")
        out[j.get("name")] = {
            "kind": j.get("type"),
            "axis": [float(x) for x in (axis.get("xyz").split() if axis is not None else "1 0 0".split())],
            "lower": float(lim.get("lower")) if lim is not None and lim.get("lower") is not None else None,
            "upper": float(lim.get("upper")) if lim is not None and lim.get("upper") is not None else None,
        }
    return out


def urdf_links(path):
    return [l.get("name") for l in ET.parse(path).getroot().findall("link")]


# --------------------------------------------------------------------------
# Deterministic JSON: sorted keys, numeric lists on one line.


def fnum(x):
    x = float(x)
    if not math.isfinite(x):
        raise ValueError("non-finite number %r" % x)
    return repr(x)


def emit(obj, indent=0):
    pad = "  " * indent
    pad1 = "  " * (indent + 1)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [pad1 + json.dumps(k) + ": " + emit(obj[k], indent + 1) for k in sorted(obj)]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, (list, tuple)):
        if not obj:
            return "[]"
        if all(isinstance(v, (float, int, np.floating, np.integer)) and not isinstance(v, bool) for v in obj):
            return "[" + ", ".join(emit(v) for v in obj) + "]"
        items = [pad1 + emit(v, indent + 1) for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    if isinstance(obj, bool):
        return "true" if obj else "false"
    if obj is None:
        return "null"
    if isinstance(obj, (int, np.integer)):
        return str(int(obj))
    if isinstance(obj, (float, np.floating)):
        return fnum(obj)
    if isinstance(obj, str):
        return json.dumps(obj)
    raise TypeError(type(obj))


def vec(a):
    return [float(x) for x in np.asarray(a).reshape(-1)]


def mat(a):
    """Row-major nested list."""
    a = np.asarray(a)
    return [[float(x) for x in row] for row in a]


# --------------------------------------------------------------------------


class Chain:
    """The reduced model with the chain's angle <-> Pinocchio q conversion."""

    def __init__(self, model, names):
        self.model = model
        self.data = model.createData()
        self.names = names
        self.n = model.nv
        self.slots = []
        for name in names:
            jid = model.getJointId(name)
            jm = model.joints[jid]
            assert jm.nv == 1, name
            assert jm.nq in (1, 2), name
            self.slots.append((jm.idx_q, jm.nq, jm.idx_v))
        assert [s[2] for s in self.slots] == list(range(self.n))

    def qpin(self, q):
        out = np.zeros(self.model.nq)
        for (iq, nq, _), x in zip(self.slots, q):
            if nq == 1:
                out[iq] = x
            else:  # unbounded revolute: (cos, sin)
                out[iq] = math.cos(x)
                out[iq + 1] = math.sin(x)
        return out

    def mass_matrix(self, q):
        M = pin.crba(self.model, self.data, self.qpin(q)).copy()
        return np.triu(M) + np.triu(M, 1).T


def build(name, urdf_file, tip_candidates):
    rel_urdf = os.path.join(URDF_DIR, urdf_file)
    path = os.path.join(ROOT, rel_urdf)
    links = urdf_links(path)
    tip = next(t for t in tip_candidates if t in links)
    ujoints = urdf_joints(path)

    full = pin.buildModelFromUrdf(path)  # fixed base, no geometry
    tip_fid = full.getFrameId(tip, pin.FrameType.BODY)
    assert tip_fid < len(full.frames), tip
    chain_ids = []
    j = full.frames[tip_fid].parentJoint
    while j != 0:
        chain_ids.append(j)
        j = full.parents[j]
    chain_ids.reverse()
    locked_ids = [i for i in range(1, full.njoints) if i not in chain_ids]
    chain_names = [full.names[i] for i in chain_ids]
    locked_names = [full.names[i] for i in locked_ids]

    if locked_ids:
        model = pin.buildReducedModel(full, locked_ids, pin.neutral(full))
    else:
        model = full
    assert list(model.names)[1:] == chain_names, (list(model.names), chain_names)
    for k in range(1, model.njoints):
        assert model.parents[k] == k - 1
    fid = model.getFrameId(tip, pin.FrameType.BODY)
    assert model.frames[fid].name == tip
    chain = Chain(model, chain_names)
    n = chain.n

    joints = []
    lo, hi = np.zeros(n), np.zeros(n)
    for k, jn in enumerate(chain_names):
        u = ujoints[jn]
        if u["kind"] == "continuous":
            lo[k], hi[k] = -math.pi, math.pi
            lower = upper = None
        else:
            assert u["kind"] in ("revolute", "prismatic"), u
            lo[k], hi[k] = u["lower"], u["upper"]
            lower, upper = u["lower"], u["upper"]
        joints.append(
            {
                "name": jn,
                "kind": u["kind"],
                "axis": u["axis"],
                "lower": lower,
                "upper": upper,
                "pinocchio_type": model.joints[model.getJointId(jn)].shortname(),
            }
        )

    rng = np.random.default_rng(SEED)
    Q = rng.uniform(lo, hi, size=(NSTATES, n))
    QD = rng.uniform(-2.0, 2.0, size=(NSTATES, n))
    QDD = rng.uniform(-2.0, 2.0, size=(NSTATES, n))

    d = chain.data
    states = []
    for s in range(NSTATES):
        q, qd, qdd = Q[s], QD[s], QDD[s]
        qp = chain.qpin(q)
        M = chain.mass_matrix(q)
        nle = pin.nonLinearEffects(model, d, qp, qd).copy()
        G = pin.computeGeneralizedGravity(model, d, qp).copy()
        tau = pin.rnea(model, d, qp, qd, qdd).copy()
        C = pin.computeCoriolisMatrix(model, d, qp, qd).copy()
        pin.framesForwardKinematics(model, d, qp)
        oMf = d.oMf[fid]
        p, R = oMf.translation.copy(), oMf.rotation.copy()
        J = pin.computeFrameJacobian(model, d, qp, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3].copy()
        states.append(
            {
                "q": vec(q),
                "qd": vec(qd),
                "qdd": vec(qdd),
                "M": mat(M),
                "C": mat(C),
                "nle": vec(nle),
                "G": vec(G),
                "tau": vec(tau),
                "tip_translation": vec(p),
                "tip_rotation": mat(R),
                "tip_jacobian_linear": mat(J),
            }
        )

    with open(path, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    doc = {
        "generator": {
            "script": SCRIPT,
            "pinocchio": pin.__version__,
            "numpy": np.__version__,
            "seed": SEED,
            "states": NSTATES,
            "sampling": "numpy.random.default_rng(seed), fresh per robot: q = uniform(lower, upper, (states, n)) "
            "with [-pi, pi] for continuous joints, then qd = uniform(-2, 2, (states, n)), then qdd likewise",
        },
        "robot": name,
        "urdf": rel_urdf.replace(os.sep, "/"),
        "urdf_sha256": sha,
        "tip": tip,
        "dof": n,
        "joints": joints,
        "locked_joints": [
            {"name": jn, "kind": ujoints[jn]["kind"], "q": 0.0} for jn in locked_names
        ],
        "note": NOTES[name],
        "gravity": vec(model.gravity.linear),
        "pinocchio_model": {
            "njoints": int(model.njoints),
            "nq": int(model.nq),
            "nv": int(model.nv),
            "total_mass": float(pin.computeTotalMass(model)),
            "fixed_to_world_mass": float(model.inertias[0].mass),
            "full_model_njoints": int(full.njoints),
            "full_model_nq": int(full.nq),
            "full_model_nv": int(full.nv),
        },
        "conventions": {
            "matrices": "row-major nested lists: M[i][j], C[i][j] (n x n), tip_rotation[i][j] (3 x 3, world <- tip), "
            "tip_jacobian_linear[i][j] (3 x n, rows x y z)",
            "q": "one angle (rad) or displacement (m) per chain joint, in chain order; a continuous joint's angle "
            "theta is Pinocchio's (cos theta, sin theta)",
            "njoints": "Pinocchio's count, including the universe joint 0; total_mass excludes the links welded to "
            "the world (fixed_to_world_mass)",
            "M": "pinocchio.crba, symmetrised from its upper triangle",
            "C": "pinocchio.computeCoriolisMatrix (Christoffel-consistent: Mdot - 2C skew)",
            "nle": "C(q, qd) qd + G(q), pinocchio.nonLinearEffects",
            "G": "pinocchio.computeGeneralizedGravity",
            "tau": "pinocchio.rnea(q, qd, qdd) = M qdd + nle",
            "tip": "frame placement of the tip link in the world (framesForwardKinematics); Jacobian from "
            "computeFrameJacobian in LOCAL_WORLD_ALIGNED, its linear rows",
        },
        "states": states,
    }
    check(chain, fid, doc)
    independent_check(path, doc)
    return doc


# --------------------------------------------------------------------------
# Sanity checks


def check(chain, fid, doc):
    model, d = chain.model, chain.data
    worst = {}

    def note(key, v):
        worst[key] = max(worst.get(key, 0.0), float(v))

    for k, st in enumerate(doc["states"]):
        q, qd, qdd = (np.array(st[x]) for x in ("q", "qd", "qdd"))
        M, C = np.array(st["M"]), np.array(st["C"])
        nle, G, tau = np.array(st["nle"]), np.array(st["G"]), np.array(st["tau"])
        raw = pin.crba(model, d, chain.qpin(q))
        # crba fills the upper triangle; check it also matches any lower part filled
        assert np.array_equal(np.triu(raw), np.triu(M))
        assert np.min(np.linalg.eigvalsh(M)) > 0, "M not positive definite"
        scale = 1.0 + np.max(np.abs(tau))
        note("tau - (M qdd + nle)", np.max(np.abs(tau - (M @ qdd + nle))) / scale)
        note("C qd + G - nle", np.max(np.abs(C @ qd + G - nle)) / (1.0 + np.max(np.abs(nle))))
        g2 = pin.rnea(model, d, chain.qpin(q), np.zeros(chain.n), np.zeros(chain.n))
        note("G - rnea(q,0,0)", np.max(np.abs(G - g2)))
        R = np.array(st["tip_rotation"])
        note("R^T R - I", np.max(np.abs(R.T @ R - np.eye(3))))
        if k < 6:
            h = 1e-6
            Mp, Mm = chain.mass_matrix(q + h * qd), chain.mass_matrix(q - h * qd)
            Mdot = (Mp - Mm) / (2 * h)
            N = Mdot - 2 * C
            note("Mdot - 2C skew (fd)", np.max(np.abs(N + N.T)) / (1.0 + np.max(np.abs(Mdot))))
            pin.framesForwardKinematics(model, d, chain.qpin(q + h * qd))
            pp = d.oMf[fid].translation.copy()
            pin.framesForwardKinematics(model, d, chain.qpin(q - h * qd))
            pm = d.oMf[fid].translation.copy()
            J = np.array(st["tip_jacobian_linear"])
            note("J qd - dp/dt (fd)", np.max(np.abs(J @ qd - (pp - pm) / (2 * h))))
    limits = {
        "tau - (M qdd + nle)": 1e-12,
        "C qd + G - nle": 1e-12,
        "G - rnea(q,0,0)": 1e-12,
        "R^T R - I": 1e-14,
        "Mdot - 2C skew (fd)": 1e-7,
        "J qd - dp/dt (fd)": 1e-7,
    }
    for key, v in worst.items():
        status = "ok" if v <= limits[key] else "FAIL"
        print("  %-22s %.3e  (limit %.0e) %s" % (key, v, limits[key], status))
        if status != "ok":
            raise SystemExit("sanity check failed for %s: %s" % (doc["robot"], key))

# --------------------------------------------------------------------------
# An independent check of Pinocchio's reading of the URDF: forward kinematics
# and Jacobians composed here from the XML (rpy = Rz(yaw) Ry(pitch) Rx(roll)),
# M = sum of m Jv^T Jv + Jw^T (R I R^T) Jw over all links (locked joints at 0),
# G = -sum of m Jv^T g.


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def axis_angle(a, t):
    a = np.asarray(a, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def origin_of(el):
    o = el.find("origin") if el is not None else None
    xyz = [float(x) for x in o.get("xyz", "0 0 0").split()] if o is not None else [0.0, 0.0, 0.0]
    rpy = [float(x) for x in o.get("rpy", "0 0 0").split()] if o is not None else [0.0, 0.0, 0.0]
    return np.array(xyz), rpy_matrix(*rpy)


class UrdfTree:
    def __init__(self, path):
        root = ET.parse(path).getroot()
        self.links = {}
        for l in root.findall("link"):
            i = l.find("inertial")
            if i is None:
                self.links[l.get("name")] = None
                continue
            t = i.find("inertia")
            g = lambda k: float(t.get(k, "0"))
            I = np.array([[g("ixx"), g("ixy"), g("ixz")], [g("ixy"), g("iyy"), g("iyz")], [g("ixz"), g("iyz"), g("izz")]])
            c, Rc = origin_of(i)
            self.links[l.get("name")] = (float(i.find("mass").get("value")), c, Rc @ I @ Rc.T)
        self.joints = {}
        self.parent_joint = {}
        for j in root.findall("joint"):
            ax = j.find("axis")
            axis = np.array([float(x) for x in ax.get("xyz").split()]) if ax is not None else np.array([1.0, 0, 0])
            xyz, R = origin_of(j)
            child = j.find("child").get("link")
            self.joints[j.get("name")] = (j.get("type"), j.find("parent").get("link"), child, xyz, R, axis)
            self.parent_joint[child] = j.get("name")
        roots = [l for l in self.links if l not in self.parent_joint]
        assert len(roots) == 1, roots
        self.root = roots[0]

    def kinematics(self, qmap):
        """World placement (p, R) of every link, and per joint (world axis, world origin)."""
        pose = {self.root: (np.zeros(3), np.eye(3))}
        jw = {}
        pending = list(self.joints)
        while pending:
            rest = []
            for jn in pending:
                kind, parent, child, xyz, Ro, axis = self.joints[jn]
                if parent not in pose:
                    rest.append(jn)
                    continue
                pp, Rp = pose[parent]
                o, Rj = pp + Rp @ xyz, Rp @ Ro
                a = Rj @ (axis / np.linalg.norm(axis))
                jw[jn] = (kind, a, o)
                t = qmap.get(jn, 0.0)
                if kind in ("revolute", "continuous"):
                    pose[child] = (o, Rj @ axis_angle(axis, t))
                elif kind == "prismatic":
                    pose[child] = (o + a * t, Rj)
                else:
                    assert kind == "fixed", kind
                    pose[child] = (o, Rj)
            assert len(rest) < len(pending)
            pending = rest
        return pose, jw

    def ancestors(self, link):
        out = set()
        while link in self.parent_joint:
            jn = self.parent_joint[link]
            out.add(jn)
            link = self.joints[jn][1]
        return out

    def jacobians(self, chain, pose, jw, link, point):
        anc = self.ancestors(link)
        n = len(chain)
        Jv, Jw = np.zeros((3, n)), np.zeros((3, n))
        for k, jn in enumerate(chain):
            if jn not in anc:
                continue
            kind, a, o = jw[jn]
            if kind == "prismatic":
                Jv[:, k] = a
            else:
                Jv[:, k] = np.cross(a, point - o)
                Jw[:, k] = a
        return Jv, Jw

    def dynamics(self, chain, q, gravity, tip):
        pose, jw = self.kinematics(dict(zip(chain, q)))
        n = len(chain)
        M, G = np.zeros((n, n)), np.zeros(n)
        for link, inert in self.links.items():
            if inert is None or inert[0] == 0.0 and not inert[2].any():
                continue
            m, c, I = inert
            p, R = pose[link]
            com = p + R @ c
            Jv, Jw = self.jacobians(chain, pose, jw, link, com)
            M += m * Jv.T @ Jv + Jw.T @ (R @ I @ R.T) @ Jw
            G -= m * Jv.T @ gravity
        pt, Rt = pose[tip]
        Jt, _ = self.jacobians(chain, pose, jw, tip, pt)
        return M, G, pt, Rt, Jt


def independent_check(path, doc):
    tree = UrdfTree(path)
    chain = [j["name"] for j in doc["joints"]]
    g = np.array(doc["gravity"])
    worst = {"M": 0.0, "G": 0.0, "tip": 0.0, "J": 0.0}
    for st in doc["states"]:
        M, G, p, R, J = tree.dynamics(chain, st["q"], g, doc["tip"])
        worst["M"] = max(worst["M"], np.max(np.abs(M - np.array(st["M"]))))
        worst["G"] = max(worst["G"], np.max(np.abs(G - np.array(st["G"]))))
        worst["tip"] = max(worst["tip"], np.max(np.abs(p - np.array(st["tip_translation"]))),
                           np.max(np.abs(R - np.array(st["tip_rotation"]))))
        worst["J"] = max(worst["J"], np.max(np.abs(J - np.array(st["tip_jacobian_linear"]))))
    for key, v in worst.items():
        status = "ok" if v <= 1e-12 else "FAIL"
        print("  independent %-10s %.3e  (limit 1e-12) %s" % (key, v, status))
        if status != "ok":
            raise SystemExit("independent check failed for %s: %s" % (doc["robot"], key))


def main():
    os.makedirs(os.path.join(ROOT, OUT_DIR), exist_ok=True)
    for name, urdf_file, tips in ROBOTS:
        print("%s (%s):" % (name, urdf_file))
        doc = build(name, urdf_file, tips)
        out = os.path.join(ROOT, OUT_DIR, name + ".json")
        text = emit(doc) + "\n"
        json.loads(text)  # valid JSON
        with open(out, "w", newline="\n") as f:
            f.write(text)
        print("  wrote %s: dof %d, tip %s, locked %s" % (
            os.path.relpath(out, ROOT), doc["dof"], doc["tip"], [j["name"] for j in doc["locked_joints"]] or "none"))


if __name__ == "__main__":
    sys.exit(main())
