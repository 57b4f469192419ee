//! CSV files of a walk.

use std::fmt::Write as _;
use std::path::Path;

use biped_dynamics::model::point;
use biped_dynamics::Model;

use super::{derive, write_file, OutputError};
use crate::walk::Walk;

/// Header of [`write_trajectory`]'s file.
pub const TRAJECTORY_HEADER: &str = "t,step,t_step,pre_impact,r0,q1,q2,q3,dq1,dq2,dq3,u1,u2,work,\
                                     kinetic_energy,potential_energy,hip_x,hip_z,hip_vx,hip_vz,swing_foot_x,swing_foot_z";

/// The trajectory samples: time (s), 1-based step, time in the step, `pre_impact` (1 for the
/// state just before an impact), stance-foot x `r0`, state, applied torques, cumulative
/// positive work (J), energies (J), hip position (world, m) and velocity (m/s), swing-foot
/// position (world, m).
pub fn write_trajectory<M: Model>(walk: &Walk, path: &Path) -> Result<(), OutputError> {
    let mut out = String::with_capacity(220 * (walk.samples.len() + 1));
    out.push_str(TRAJECTORY_HEADER);
    out.push('\n');
    for s in &walk.samples {
        let d = derive::<M>(s);
        let h = d.points[point::HIP];
        let f = d.points[point::SWING_FOOT];
        let x = &s.x;
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            s.t,
            s.step,
            s.t_step,
            u8::from(s.pre_impact),
            s.r0,
            x[0],
            x[1],
            x[2],
            x[3],
            x[4],
            x[5],
            s.u[0],
            s.u[1],
            s.work,
            d.ke,
            d.pe,
            h[0],
            h[1],
            d.hip_velocity[0],
            d.hip_velocity[1],
            f[0],
            f[1]
        );
    }
    write_file(path, &out)
}

/// Header of [`write_steps`]'s file.
pub const STEPS_HEADER: &str = "step,t_start,duration,length,velocity,frequency,r0,work,\
                                ke_minus,ke_plus,impact_loss,integrator_steps,\
                                q1_start,q2_start,q3_start,dq1_start,dq2_start,dq3_start,\
                                q1_minus,q2_minus,q3_minus,dq1_minus,dq2_minus,dq3_minus,\
                                q1_plus,q2_plus,q3_plus,dq1_plus,dq2_plus,dq3_plus";

/// The per-step records.
pub fn write_steps(walk: &Walk, path: &Path) -> Result<(), OutputError> {
    let mut out = String::with_capacity(400 * (walk.steps.len() + 1));
    out.push_str(STEPS_HEADER);
    out.push('\n');
    for s in &walk.steps {
        let _ = write!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            s.step,
            s.t_start,
            s.duration,
            s.length,
            s.velocity,
            s.frequency,
            s.r0,
            s.work,
            s.ke_minus,
            s.ke_plus,
            s.impact_loss(),
            s.integrator_steps
        );
        for v in s.x_start.iter().chain(&s.x_minus).chain(&s.x_plus) {
            let _ = write!(out, ",{v}");
        }
        out.push('\n');
    }
    write_file(path, &out)
}
