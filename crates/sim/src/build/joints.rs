//! Joints (two markers at the joint, z along its axis, the mbd joint from
//! marker j to marker i, so the joint coordinate is part i relative to part
//! j), couplers between two joints, and prescribed motions.

use clonk_mbd::{JointKind, PrescribedRotation};
use clonk_model::spec::JointKind as FileJointKind;

use super::assembly::Assembly;
use super::forces::LawFn;
use super::{frame_z, mbd, quat_of, rigid, unsupported, v3, BuildError, JointHandle};
use clonk_mbd::rotation::V3;

/// Adds every joint of the model.
pub(super) fn add_joints(cx: &mut Assembly<'_>) -> Result<Vec<JointHandle>, BuildError> {
    let model = cx.model;
    let mut joints: Vec<JointHandle> = Vec::new();
    for j in &model.joints {
        let item = format!("joint `{}`", j.name);
        let at = v3(j.at);
        let axis = j.axis.map(v3);
        let (oi, oj) = match j.kind {
            FileJointKind::Fixed | FileJointKind::Spherical => {
                let o = quat_of(&model.parts[j.i.part].rotation);
                (o, o)
            }
            FileJointKind::Universal => {
                let (a, b) = (axis.unwrap_or(V3::x()), j.axis_j.map(v3).unwrap_or(V3::y()));
                let z = a.cross(&b);
                (frame_z(z, Some(a)), frame_z(z, Some(a)))
            }
            _ => {
                let f = frame_z(axis.unwrap_or(V3::z()), None);
                (f, f)
            }
        };
        // A marker on a superelement node sits at the node; its partner
        // goes there too.
        let (mi, mj) = if cx.node_of(j.i).is_some() {
            let (mi, p) = cx.marker_on(&item, j.i, at, oi)?;
            (mi, cx.marker_on(&item, j.j, p, oj)?.0)
        } else {
            let (mj, p) = cx.marker_on(&item, j.j, at, oj)?;
            (cx.marker_on(&item, j.i, p, oi)?.0, mj)
        };
        let kind = match j.kind {
            FileJointKind::Fixed => JointKind::Fixed,
            FileJointKind::Revolute => JointKind::Revolute,
            FileJointKind::Translational => JointKind::Translational,
            FileJointKind::Cylindrical => JointKind::Cylindrical,
            FileJointKind::Spherical => JointKind::Spherical,
            FileJointKind::Universal => JointKind::Universal,
            FileJointKind::Planar => JointKind::Planar,
        };
        // Marker j first: the joint measures part i relative to part j.
        mbd(&item, cx.sys.add_joint(&j.name, kind, mj, mi))?;
        joints.push(JointHandle {
            name: j.name.clone(),
            kind: j.kind,
            marker_i: mi,
            marker_j: mj,
            body_i: rigid(cx.body[j.i.part]),
            body_j: rigid(cx.body[j.j.part]),
            frame_i: cx.body[j.i.part],
            frame_j: cx.body[j.j.part],
        });
    }
    Ok(joints)
}

/// Adds the couplers (a final drive: one joint rate a ratio of another).
pub(super) fn add_couplers(
    cx: &mut Assembly<'_>,
    joints: &[JointHandle],
) -> Result<(), BuildError> {
    let model = cx.model;
    for c in &model.couplers {
        let (a, b) = (&joints[c.joints[1]], &joints[c.joints[0]]);
        mbd(
            &format!("coupler `{}`", c.name),
            cx.sys.add_coupler(
                &c.name,
                [a.marker_j, a.marker_i],
                [b.marker_j, b.marker_i],
                c.ratio,
            ),
        )?;
    }
    Ok(())
}

/// Adds the prescribed motions (rotations of revolute and cylindrical joints).
pub(super) fn add_motions(cx: &mut Assembly<'_>, joints: &[JointHandle]) -> Result<(), BuildError> {
    let model = cx.model;
    for m in &model.motions {
        let jh = &joints[m.joint];
        if jh.kind != FileJointKind::Revolute && jh.kind != FileJointKind::Cylindrical {
            return Err(unsupported(
                format!("motion `{}`", m.name),
                "only rotations of revolute and cylindrical joints are prescribed",
            ));
        }
        let law = LawFn {
            law: m.law.clone(),
            scale: 1.0,
        };
        mbd(
            &format!("motion `{}`", m.name),
            cx.sys.add_constraint(Box::new(PrescribedRotation::new(
                &m.name,
                jh.marker_j,
                jh.marker_i,
                Box::new(law),
            ))),
        )?;
    }
    Ok(())
}
