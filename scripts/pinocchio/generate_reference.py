#!/usr/bin/env python3
"""Reference dynamics from Pinocchio for robot_model's tests, written in robot_model's convention.

Setup (once):
    python3 -m venv .venv && .venv/bin/pip install pin numpy
Run from the repository root:
    .venv/bin/python scripts/pinocchio/generate_reference.py
Writes robot_model/tests/data/pinocchio_a1.json and pinocchio_paper_b.json (committed, so
`cargo test` needs no Python).

Conventions converted here (robot_model's are in robot_model/src/lib.rs):
- Pinocchio's free-flyer q = [p, qx, qy, qz, qw, joints], v = [v_body, w_body, joints], joints in
  its own tree order (FL, FR, RL, RR for these files): every joint is mapped BY NAME.
- Ours: quaternion [w, x, y, z], v = [v_world, w_body, joints in FR, FL, RR, RL order].
  v_pin = A v_ours with A = blkdiag(R^T, I3, P) (P the joint permutation), so
  M_ours = A^T M_pin A, generalized forces tau_ours = A^T tau_pin (world-frame base force),
  and accelerations: d/dt(R v_body) = R (a_body + w x v_body), i.e.
  a_pin_lin = R^T a_world - w x v_body.
- External forces: a world-frame force F at world point P on a link becomes, for Pinocchio, the
  wrench (F, P x F) about the world origin moved into the local frame of the link's joint.
Gravity is Pinocchio's default, 9.81 m/s^2 along -z.
"""

import json
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "robot_model" / "tests" / "data"
LEGS = ["FR", "FL", "RR", "RL"]
PARTS = ["hip", "thigh", "calf"]
N_STATES = 24


def canonical_names():
    return [f"{leg}_{part}_joint" for leg in LEGS for part in PARTS]


class Converter:
    def __init__(self, model):
        self.model = model
        self.names = canonical_names()
        self.idx_q = []
        self.idx_v = []
        for n in self.names:
            jid = model.getJointId(n)
            assert jid < model.njoints, f"joint {n} missing"
            self.idx_q.append(model.joints[jid].idx_q)
            self.idx_v.append(model.joints[jid].idx_v)

    def q_pin(self, s):
        q = np.zeros(self.model.nq)
        q[0:3] = s["base_pos"]
        w, x, y, z = s["base_quat"]
        q[3:7] = [x, y, z, w]
        for k, i in enumerate(self.idx_q):
            q[i] = s["q"][k]
        return q

    def rot(self, s):
        w, x, y, z = s["base_quat"]
        return pin.Quaternion(w, x, y, z).toRotationMatrix()

    def a_matrix(self, s):
        """v_pin = A v_ours."""
        a = np.zeros((18, 18))
        a[0:3, 0:3] = self.rot(s).T
        a[3:6, 3:6] = np.eye(3)
        for k, i in enumerate(self.idx_v):
            a[i, 6 + k] = 1.0
        return a

    def v_pin(self, s):
        v_ours = np.concatenate([s["base_lin_vel"], s["base_ang_vel"], s["qd"]])
        return self.a_matrix(s) @ v_ours

    def acc_to_pin(self, s, acc):
        """acc: (lin_world, ang_base, qdd canonical) -> Pinocchio's a."""
        r = self.rot(s)
        v_body = r.T @ np.asarray(s["base_lin_vel"])
        w = np.asarray(s["base_ang_vel"])
        a = np.zeros(18)
        a[0:3] = r.T @ np.asarray(acc[0]) - np.cross(w, v_body)
        a[3:6] = acc[1]
        for k, i in enumerate(self.idx_v):
            a[i] = acc[2][k]
        return a

    def acc_from_pin(self, s, a):
        r = self.rot(s)
        v_body = r.T @ np.asarray(s["base_lin_vel"])
        w = np.asarray(s["base_ang_vel"])
        lin = r @ (a[0:3] + np.cross(w, v_body))
        return {
            "base_lin_acc": lin.tolist(),
            "base_ang_acc": a[3:6].tolist(),
            "joint_acc": {n: float(a[i]) for n, i in zip(self.names, self.idx_v)},
        }

    def force_from_pin(self, s, tau):
        r = self.rot(s)
        return {
            "base_force": (r @ tau[0:3]).tolist(),
            "base_torque": tau[3:6].tolist(),
            "joint_tau": {n: float(tau[i]) for n, i in zip(self.names, self.idx_v)},
        }

    def tau_pin(self, tau):
        t = np.zeros(18)
        for k, i in enumerate(self.idx_v):
            t[i] = tau[k]
        return t


def random_unit_quat(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def fext_for(model, data, q, forces):
    """forces: list of (link name, F world, P world) -> Pinocchio's per-joint local forces."""
    pin.forwardKinematics(model, data, q)
    out = pin.StdVec_Force()
    for _ in range(model.njoints):
        out.append(pin.Force.Zero())
    for link, f, p in forces:
        jid = model.frames[model.getFrameId(link)].parentJoint
        world = pin.Force(np.asarray(f), np.cross(p, f))
        out[jid] = out[jid] + data.oMi[jid].actInv(world)
    return out


def generate(urdf_name, out_name, seed, armature=None):
    path = ROOT / "robots" / urdf_name
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    assert np.allclose(model.gravity.linear, [0, 0, -9.81])
    conv = Converter(model)
    lower = model.lowerPositionLimit
    upper = model.upperPositionLimit
    rng = np.random.default_rng(seed)
    model_arm = None
    if armature is not None:
        model_arm = model.copy()
        model_arm.armature[6:] = armature
    data = model.createData()
    states = []
    for n in range(N_STATES):
        s = {
            "base_pos": rng.uniform(-1, 1, 3).tolist(),
            "base_quat": random_unit_quat(rng).tolist(),
            "base_lin_vel": rng.uniform(-1.5, 1.5, 3).tolist(),
            "base_ang_vel": rng.uniform(-3, 3, 3).tolist(),
        }
        qs = [rng.uniform(lower[i], upper[i]) for i in conv.idx_q]
        if n == 0:  # one quiet standing-like state as a readable sanity case
            s["base_lin_vel"] = [0.0, 0.0, 0.0]
            s["base_ang_vel"] = [0.0, 0.0, 0.0]
            qs = [0.0, 0.9, -1.8] * 4
        s["q"] = qs
        s["qd"] = ([0.0] * 12) if n == 0 else rng.uniform(-6, 6, 12).tolist()
        s["tau"] = rng.uniform(-25, 25, 12).tolist()
        q = conv.q_pin(s)
        v = conv.v_pin(s)
        tau = conv.tau_pin(s["tau"])

        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        feet = {}
        for leg in LEGS:
            fid = model.getFrameId(f"{leg}_foot")
            feet[leg] = data.oMf[fid].translation.copy()

        forces = [
            (model.frames[model.getFrameId(f"{leg}_foot")].name, rng.uniform(-60, 60, 3), feet[leg])
            for leg in LEGS
        ]
        # the contact forces act on the calf: the foot frame's parent joint is the calf joint
        fext = fext_for(model, data, q, forces)
        ext_json = [
            {"leg": leg, "force_world": f.tolist(), "point_world": p.tolist()}
            for leg, (_, f, p) in zip(LEGS, forces)
        ]

        acc_in = (
            rng.uniform(-4, 4, 3).tolist(),
            rng.uniform(-8, 8, 3).tolist(),
            rng.uniform(-30, 30, 12).tolist(),
        )
        a_pin_in = conv.acc_to_pin(s, acc_in)

        exp = {}
        exp["forward"] = conv.acc_from_pin(s, pin.aba(model, data, q, v, tau))
        exp["forward_fext"] = conv.acc_from_pin(s, pin.aba(model, data, q, v, tau, fext))
        exp["inverse"] = conv.force_from_pin(s, pin.rnea(model, data, q, v, a_pin_in))
        exp["inverse_fext"] = conv.force_from_pin(s, pin.rnea(model, data, q, v, a_pin_in, fext))
        exp["nonlinear_effects"] = conv.force_from_pin(
            s, pin.rnea(model, data, q, v, conv.acc_to_pin(s, ([0.0] * 3, [0.0] * 3, [0.0] * 12)))
        )
        m_pin = pin.crba(model, data, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        amat = conv.a_matrix(s)
        exp["mass_matrix"] = (amat.T @ m_pin @ amat).tolist()

        # kinematics
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        exp["foot_pos_world"] = {leg: feet[leg].tolist() for leg in LEGS}
        jac = {}
        for leg in LEGS:
            fid = model.getFrameId(f"{leg}_foot")
            j = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
            jac[leg] = (j @ amat).tolist()
        exp["contact_jacobian"] = jac
        exp["com_world"] = pin.centerOfMass(model, data, q).tolist()
        exp["kinetic_energy"] = float(pin.computeKineticEnergy(model, data, q, v))
        pin.computeCentroidalMomentum(model, data, q, v)
        exp["centroidal_momentum"] = {
            "linear": data.hg.linear.tolist(),
            "angular": data.hg.angular.tolist(),
        }
        if model_arm is not None:
            data_arm = model_arm.createData()
            exp["forward_armature"] = conv.acc_from_pin(s, pin.aba(model_arm, data_arm, q, v, tau))
            exp["inverse_armature"] = conv.force_from_pin(
                s, pin.rnea(model_arm, data_arm, q, v, a_pin_in)
            )
            ma = pin.crba(model_arm, data_arm, q)
            ma = np.triu(ma) + np.triu(ma, 1).T
            exp["mass_matrix_armature"] = (amat.T @ ma @ amat).tolist()

        states.append(
            {
                "base_pos": s["base_pos"],
                "base_quat": s["base_quat"],
                "base_lin_vel": s["base_lin_vel"],
                "base_ang_vel": s["base_ang_vel"],
                "joints": {
                    name: {"q": s["q"][k], "qd": s["qd"][k], "tau": s["tau"][k]}
                    for k, name in enumerate(conv.names)
                },
                "external_forces": ext_json,
                "inverse_input": {
                    "base_lin_acc": acc_in[0],
                    "base_ang_acc": acc_in[1],
                    "joint_acc": {name: acc_in[2][k] for k, name in enumerate(conv.names)},
                },
                "expected": exp,
            }
        )

    doc = {
        "generator": "scripts/pinocchio/generate_reference.py",
        "pinocchio_version": pin.__version__,
        "urdf": f"robots/{urdf_name}",
        "seed": seed,
        "gravity": [0.0, 0.0, -9.81],
        "armature": armature,
        "total_mass": float(sum(i.mass for i in model.inertias)),
        "velocity_order": ["base_lin_x", "base_lin_y", "base_lin_z", "base_ang_x", "base_ang_y", "base_ang_z"]
        + conv.names,
        "notes": "states and results in robot_model's convention: quat [w,x,y,z], base_lin_vel/acc world, "
        "base_ang_vel/acc base, joints by name; external forces are world forces at world points on "
        "each leg's calf; inverse* use inverse_input; mass_matrix rows/cols in velocity_order",
        "states": states,
    }
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / out_name).write_text(json.dumps(doc, separators=(",", ":")) + "\n")
    print(f"wrote {OUT / out_name}: {len(states)} states")


if __name__ == "__main__":
    generate("a1.urdf", "pinocchio_a1.json", seed=3, armature=0.01)
    generate("paper-b.urdf", "pinocchio_paper_b.json", seed=4)
