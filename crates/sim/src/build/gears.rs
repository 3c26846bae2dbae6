//! Gear pairs: the one mapping from a model's gear data onto the gear
//! crate's ISO 6336 geometry and mesh (used by the builder and by
//! `clonk gear`).

use clonk_gear::{
    ContactLaw, GearMesh, GearPairGeometry, IsoMeshOptions, MeshStiffness, StiffnessVariation,
};
use clonk_model::model::GearPair;

use std::sync::Arc;

use clonk_gear::GearPairElement;
use clonk_mbd::force::ForceElement;
use clonk_mbd::marker::MarkerId;
use clonk_model::model::Model;

use clonk_model::spec::JointKind as FileJointKind;

use super::assembly::Assembly;
use super::forces::Shared;
use super::{frame_z, mbd, unsupported, v3, BuildError, GearHandle};

/// The ISO 6336 geometry of a gear pair given by tooth data. Validation
/// (`clonk check`) already requires teeth, normal module, pressure angle
/// and face width for such a pair; helix angle and profile shifts default
/// to 0 (a spur pair of standard teeth), the basic-rack dedendum and the
/// blank ratios to ISO 6336-1's (solid blank, rim of 5 m_n). A pair given
/// by `radii` has no ISO geometry: the error names the missing key.
pub fn iso_geometry(pair: &GearPair) -> Result<GearPairGeometry, String> {
    let d = &pair.data;
    let need = |key: &str| {
        format!(
            "{}: gear pair `{}` has no `{key}`, which ISO 6336 needs (a pair given by `radii` is a constant-stiffness lash mesh and has no ISO figures)",
            pair.source.display(),
            pair.name
        )
    };
    let def = GearPairGeometry::default();
    Ok(GearPairGeometry {
        teeth: d.teeth.ok_or_else(|| need("teeth"))?,
        normal_module: d.normal_module.ok_or_else(|| need("normal_module"))?,
        pressure_angle: d.pressure_angle.ok_or_else(|| need("pressure_angle"))?,
        helix_angle: d.helix_angle.unwrap_or(0.0),
        profile_shift: d.profile_shift.unwrap_or([0.0, 0.0]),
        face_width: d.face_width.ok_or_else(|| need("face_width"))?,
        centre_distance: d.centre_distance,
        tip_diameter: d.tip_diameter,
        dedendum: d.dedendum.unwrap_or(def.dedendum),
        web_ratio: d.web_ratio.unwrap_or(def.web_ratio),
        rim_ratio: d.rim_ratio.unwrap_or(def.rim_ratio),
        backlash: d.backlash,
        ..def
    })
}

/// The mesh force law of a gear pair: a constant-stiffness lash mesh on
/// its pitch radii (seed 000 eq. 4-5), or the ISO 6336 mesh of its tooth
/// data, mean or time-varying.
pub(crate) fn gear_mesh(g: &GearPair) -> Result<GearMesh, BuildError> {
    let item = format!("gear pair `{}`", g.name);
    let d = &g.data;
    let gear = |source| BuildError::Gear {
        item: item.clone(),
        source,
    };
    let law = ContactLaw {
        restitution: d.restitution.unwrap_or(1.0),
        mesh_damping: d.mesh_damping.unwrap_or(0.0),
        damping_ramp: 1e-6,
        ..ContactLaw::default()
    };
    if let (Some(r), Some(k)) = (d.radii, d.stiffness) {
        return GearMesh::lash_by_radii(r, k, d.backlash, law).map_err(gear);
    }
    let geo = iso_geometry(g).map_err(|reason| BuildError::Unsupported {
        item: item.clone(),
        reason,
    })?;
    let iso = MeshStiffness::compute(&geo).map_err(gear)?;
    let variation = if d.time_varying {
        StiffnessVariation::ContactLines
    } else {
        StiffnessVariation::Mean
    };
    let opts = IsoMeshOptions {
        variation,
        law,
        ..IsoMeshOptions::default()
    };
    GearMesh::from_iso(&iso, &opts).map_err(gear)
}

/// Adds every gear pair as a [`GearPairElement`] on four markers (each
/// gear and its bearing's other part, at the bearing joint of the gear);
/// returns the handles and the two bearing joints of each pair.
pub(super) fn add_gear_pairs(
    cx: &mut Assembly<'_>,
) -> Result<(Vec<GearHandle>, Vec<[usize; 2]>), BuildError> {
    let model = cx.model;
    let mut gears: Vec<GearHandle> = Vec::new();
    let mut gear_bearings: Vec<[usize; 2]> = Vec::new();
    for g in &model.gear_pairs {
        let item = format!("gear pair `{}`", g.name);
        let (pinion, wheel) = match (g.pinion, g.wheel) {
            (Some(p), Some(w)) => (p, w),
            _ => {
                return Err(unsupported(
                    item,
                    "a gear pair in a model needs `pinion` and `wheel`",
                ))
            }
        };
        let mut mk = [MarkerId(0); 4];
        let mut bearings = [0usize; 2];
        for (k, part) in [pinion, wheel].into_iter().enumerate() {
            let ji = bearing_joint(model, part).ok_or_else(|| {
                unsupported(
                    item.clone(),
                    format!(
                        "part `{}` has no revolute or cylindrical joint (its bearing)",
                        model.parts[part].name
                    ),
                )
            })?;
            bearings[k] = ji;
            let j = &model.joints[ji];
            let f = frame_z(v3(j.axis.unwrap_or([0.0, 0.0, 1.0])), None);
            let other = if j.i.part == part { j.j.part } else { j.i.part };
            let at = v3(j.at);
            mk[2 * k] = cx.marker_at(&item, other, at, f)?;
            mk[2 * k + 1] = cx.marker_at(&item, part, at, f)?;
        }
        let mesh = gear_mesh(g)?;
        let el = Arc::new(GearPairElement::new(
            &g.name, mk[0], mk[1], mk[2], mk[3], mesh,
        ));
        let shared: Arc<dyn ForceElement> = el.clone();
        mbd(&item, cx.sys.add_force(Box::new(Shared(shared))))?;
        gears.push(GearHandle {
            name: g.name.clone(),
            element: el,
            parts: [pinion, wheel],
        });
        gear_bearings.push(bearings);
    }
    Ok((gears, gear_bearings))
}

/// The first revolute (else cylindrical) joint holding `part`.
pub(super) fn bearing_joint(model: &Model, part: usize) -> Option<usize> {
    let on = |k: FileJointKind| {
        model
            .joints
            .iter()
            .position(|j| j.kind == k && (j.i.part == part || j.j.part == part))
    };
    on(FileJointKind::Revolute).or_else(|| on(FileJointKind::Cylindrical))
}
