//! Joint-space inertia matrix: composite-rigid-body algorithm, then the change to the crate's
//! velocity convention (world-frame base linear velocity).

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::model::{BODY_COUNT, DOF, JOINT_COUNT, PARENT, RobotModel};
use crate::spatial::{Force, Transform};
use crate::state::RobotState;

impl RobotModel {
    /// The 18x18 mass matrix `M` in the crate's velocity ordering: kinetic energy = ½ vᵀ M v.
    ///
    /// Depends on the joint angles and the base orientation (the latter only through the
    /// world-frame linear velocity: with body-frame velocities `ν_b = A v`, `M = Aᵀ M_b A`).
    pub fn mass_matrix(&self, state: &RobotState) -> SMatrix<f64, DOF, DOF> {
        let mut xf = [Transform::IDENTITY; BODY_COUNT];
        for i in 1..BODY_COUNT {
            xf[i] = self.joint(i - 1).transform(state.q[i - 1]);
        }
        let mut ic = self.spatial_inertias;
        for i in (1..BODY_COUNT).rev() {
            let up = xf[i].inertia_to_parent(&ic[i]);
            ic[PARENT[i]] += up;
        }

        // Body-coordinate matrix: indices 0..3 base angular, 3..6 base linear, 6.. joints.
        let mut mb = SMatrix::<f64, DOF, DOF>::zeros();
        mb.fixed_view_mut::<6, 6>(0, 0).copy_from(&ic[0]);
        for i in 1..BODY_COUNT {
            let j = i - 1;
            let s = self.joint(j).axis;
            let col = ic[i].fixed_columns::<3>(0) * s;
            let mut f = Force::new(
                col.fixed_rows::<3>(0).into_owned(),
                col.fixed_rows::<3>(3).into_owned(),
            );
            mb[(6 + j, 6 + j)] = s.dot(&f.ang) + self.armature[j];
            let mut k = i;
            while PARENT[k] != 0 {
                f = xf[k].inv_apply_force(&f);
                k = PARENT[k];
                let v = self.joint(k - 1).axis.dot(&f.ang);
                mb[(6 + j, 6 + k - 1)] = v;
                mb[(6 + k - 1, 6 + j)] = v;
            }
            f = xf[k].inv_apply_force(&f);
            for r in 0..3 {
                mb[(r, 6 + j)] = f.ang[r];
                mb[(6 + j, r)] = f.ang[r];
                mb[(3 + r, 6 + j)] = f.lin[r];
                mb[(6 + j, 3 + r)] = f.lin[r];
            }
        }

        // M = Aᵀ M_b A, where ω_b = v[3..6] and v_b = Rᵀ v[0..3].
        let r0 = state.base_quat.to_rotation_matrix().into_inner();
        let mut m = SMatrix::<f64, DOF, DOF>::zeros();
        let m_vv: Matrix3<f64> = mb.fixed_view::<3, 3>(3, 3).into_owned();
        let m_vw: Matrix3<f64> = mb.fixed_view::<3, 3>(3, 0).into_owned();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(r0 * m_vv * r0.transpose()));
        let lin_ang = r0 * m_vw;
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&lin_ang);
        m.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&lin_ang.transpose());
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&mb.fixed_view::<3, 3>(0, 0));
        for j in 0..JOINT_COUNT {
            let lin: Vector3<f64> = r0 * mb.fixed_view::<3, 1>(3, 6 + j);
            for r in 0..3 {
                m[(r, 6 + j)] = lin[r];
                m[(6 + j, r)] = lin[r];
                m[(3 + r, 6 + j)] = mb[(r, 6 + j)];
                m[(6 + j, 3 + r)] = mb[(r, 6 + j)];
            }
        }
        m.fixed_view_mut::<JOINT_COUNT, JOINT_COUNT>(6, 6)
            .copy_from(&mb.fixed_view::<JOINT_COUNT, JOINT_COUNT>(6, 6));
        m
    }
}
