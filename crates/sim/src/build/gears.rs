//! Gear pairs: the one mapping from a model's gear data onto the gear
//! crate's ISO 6336 geometry and mesh (used by the builder and by
//! `clonk gear`).

use clonk_gear::{
    ContactLaw, GearMesh, GearPairGeometry, IsoMeshOptions, MeshStiffness, StiffnessVariation,
};
use clonk_model::model::GearPair;

use super::BuildError;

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
