//! The knobs on the active subspace (the paper's solver interface moves
//! the object along its subspace "by means of a set of knobs"): `instance`
//! (free-parameter values → pose) and `project` (pose → nearest pose on the
//! subspace and its parameters). Plain functions from request to response.

use nalgebra::Isometry3;

use super::convert::{free_parameters_to_wire, pose_from_wire, pose_to_wire};
use std::sync::Arc;

use super::{code, wire, NodeState};
use pmf::solution::Solution;

/// A parameter this far outside its valid range (rad, m) is still in it
/// (range ends are found to about this).
const RANGE_SLACK: f64 = 1e-9;

/// The active solution and the grasp (`tool_to_mobile`), as the guidance
/// loop sees them (its snapshot: no lock), or the message when there is
/// none.
fn active(shared: &NodeState) -> Result<(Arc<Solution>, Isometry3<f64>), String> {
    let g = shared.feed.guided.load_full();
    let grasp = g.gp.tool_to_mobile;
    match (&g.active.subspace, g.active.has_task) {
        (_, false) => Err("no active task: set one with set_task".into()),
        (None, true) => Err(format!(
            "the active task '{}' has no solution",
            g.active.task_name
        )),
        (Some(s), true) => Ok((s.clone(), grasp)),
    }
}

/// Checks `p` against the solution's parameters: one finite value each,
/// inside one of its valid ranges. The error names the parameter.
fn check_parameters(sol: &Solution, p: &[f64]) -> Result<(), String> {
    let info = sol.params();
    if p.len() != info.len() {
        let names: Vec<_> = info.iter().map(|i| i.name).collect();
        return Err(format!(
            "parameters: {} value(s) for a {}-DOF subspace (its parameters: {names:?})",
            p.len(),
            info.len()
        ));
    }
    for (i, (x, inf)) in p.iter().zip(&info).enumerate() {
        if !x.is_finite() {
            return Err(format!(
                "parameters[{i}] ({}): non-finite value {x}",
                inf.name
            ));
        }
        let inside = inf
            .ranges
            .iter()
            .any(|&(lo, hi)| *x >= lo - RANGE_SLACK && *x <= hi + RANGE_SLACK);
        if !inside {
            return Err(format!(
                "parameters[{i}] ({}) = {x} {} is outside its valid range(s) {:?}",
                inf.name, inf.unit, inf.ranges
            ));
        }
    }
    Ok(())
}

/// Each parameter's travel from `p` (the others held): lower and upper
/// ends.
fn knobs(sol: &Solution, p: &[f64]) -> (Vec<f64>, Vec<f64>) {
    (0..p.len())
        .map(|i| sol.knob_range(i, p).unwrap_or((p[i], p[i])))
        .unzip()
}

/// Handles `instance`: the pose at the given parameters (the
/// representative's when none are given).
pub fn handle_instance(shared: &NodeState, req: &wire::InstanceRequest) -> wire::InstanceResponse {
    let fail = |code, message| wire::InstanceResponse {
        code,
        message,
        ..Default::default()
    };
    let (sol, grasp) = match active(shared) {
        Ok(x) => x,
        Err(m) => return fail(code::NO_SUBSPACE, m),
    };
    let free_parameters = free_parameters_to_wire(&sol);
    let p = if req.parameters.is_empty() {
        sol.representative_params.to_vec()
    } else {
        req.parameters.clone()
    };
    if let Err(m) = check_parameters(&sol, &p) {
        return wire::InstanceResponse {
            free_parameters,
            ..fail(code::INVALID_REQUEST, m)
        };
    }
    // The representative itself when no values are given (a numeric
    // chart's representative may lie on the chart's edge, where instance
    // from the chart's origin does not reach it).
    let pose = if req.parameters.is_empty() {
        Some(sol.representative)
    } else {
        sol.instance(&p)
    };
    match pose {
        Some(pose) => {
            let (knob_lower, knob_upper) = knobs(&sol, &p);
            wire::InstanceResponse {
                code: code::OK,
                message: format!("{}-DOF subspace at {p:?}", sol.dof()),
                free_parameters,
                knob_lower,
                knob_upper,
                parameters: p,
                pose: pose_to_wire(&pose),
                tool_pose: pose_to_wire(&(pose * grasp.inverse())),
            }
        }
        None => wire::InstanceResponse {
            free_parameters,
            ..fail(
                code::INVALID_REQUEST,
                format!("parameters: {p:?} is outside the subspace's valid region"),
            )
        },
    }
}

/// Handles `project`: the nearest pose on the subspace and its parameters.
pub fn handle_project(shared: &NodeState, req: &wire::ProjectRequest) -> wire::ProjectResponse {
    let fail = |code, message| wire::ProjectResponse {
        code,
        message,
        ..Default::default()
    };
    let (sol, grasp) = match active(shared) {
        Ok(x) => x,
        Err(m) => return fail(code::NO_SUBSPACE, m),
    };
    let given = match pose_from_wire("pose", &req.pose) {
        Ok(p) => p,
        Err(e) => return fail(code::INVALID_REQUEST, e.to_string()),
    };
    let mobile = if req.is_tool_pose {
        given * grasp
    } else {
        given
    };
    let free_parameters = free_parameters_to_wire(&sol);
    let Some((params, projected)) = sol.project(&mobile, None) else {
        return wire::ProjectResponse {
            free_parameters,
            ..fail(
                code::INVALID_REQUEST,
                "pose: no pose of the subspace near it".into(),
            )
        };
    };
    let distance = (projected.translation.vector - mobile.translation.vector).norm();
    let angle = projected.rotation.angle_to(&mobile.rotation);
    let (knob_lower, knob_upper) = knobs(&sol, &params);
    wire::ProjectResponse {
        code: code::OK,
        knob_lower,
        knob_upper,
        message: format!("{distance:.6} m and {angle:.6} rad from the subspace"),
        free_parameters,
        parameters: params.to_vec(),
        pose: pose_to_wire(&projected),
        tool_pose: pose_to_wire(&(projected * grasp.inverse())),
        distance,
        angle,
    }
}
