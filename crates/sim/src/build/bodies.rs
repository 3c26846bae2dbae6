//! Parts: a rigid body per non-ground rigid part (frame at its centre of
//! mass), a floating-frame flexible body per part that carries a component.

use std::path::PathBuf;

use clonk_mbd::{FlexibleBody, RigidBody};
use clonk_model::model::Model;

use super::assembly::Assembly;
use super::{m3, mbd, quat_of, v3, BuildError, FlexHandle, PartBody};

/// Adds every non-ground part; returns the flexible ones.
pub(super) fn add_parts(cx: &mut Assembly<'_>) -> Result<Vec<FlexHandle>, BuildError> {
    let model = cx.model;
    let mut flexible: Vec<FlexHandle> = Vec::new();
    for (pi, p) in model.parts.iter().enumerate() {
        if p.ground {
            continue;
        }
        let item = format!("part `{}`", p.name);
        if let Some(c) = p.component {
            let (file, se) = load_superelement(model, c)?;
            let comp = &model.components[c];
            let data = crate::superelement::modal_body_data(&se, &p.name).map_err(|e| {
                BuildError::Superelement {
                    at: comp.declared.clone(),
                    component: comp.name.clone(),
                    reason: format!("{}: {e}", tidy(&file).display()),
                }
            })?;
            let modes = data.n_modes();
            let fb = FlexibleBody::new(data).at(v3(p.position), quat_of(&p.rotation));
            let id = mbd(&item, cx.sys.add_flexible_body(fb))?;
            cx.body[pi] = Some(PartBody::Flexible(id));
            flexible.push(FlexHandle {
                part: p.name.clone(),
                component: comp.name.clone(),
                body: id,
                file,
                modes,
            });
            continue;
        }
        let r = m3(&p.rotation);
        let cm = v3(p.position) + r * v3(p.cm);
        let mut b = RigidBody::new(&p.name, p.mass, [1.0, 1.0, 1.0]).at(cm, quat_of(&p.rotation));
        b.inertia = m3(&p.inertia);
        let id = mbd(&item, cx.sys.add_body(b))?;
        cx.body[pi] = Some(PartBody::Rigid(id));
    }
    Ok(flexible)
}

/// How far a marker on an interface may be from the superelement's node
/// (m): the model file's marker and the mesh must agree.
pub(super) const NODE_TOLERANCE: f64 = 1e-3;

/// `a/b/../c` → `a/c` (lexically, for messages and commands).
fn tidy(p: &std::path::Path) -> PathBuf {
    use std::path::Component as C;
    let mut out: Vec<C<'_>> = Vec::new();
    for c in p.components() {
        match (c, out.last()) {
            (C::ParentDir, Some(C::Normal(_))) => {
                out.pop();
            }
            (C::CurDir, _) => {}
            _ => out.push(c),
        }
    }
    out.iter().collect()
}

/// Reads the superelement of component `c` of `model` (the file named by
/// its `superelement` key). Errors name the model file, the line of the
/// `[[component]]` entry and the `clonk reduce` command that makes the file.
pub fn load_superelement(
    model: &Model,
    c: usize,
) -> Result<(PathBuf, clonk_cms::Superelement), BuildError> {
    let comp = &model.components[c];
    let err = |reason: String| BuildError::Superelement {
        at: comp.declared.clone(),
        component: comp.name.clone(),
        reason,
    };
    let inline = tidy(&comp.source) == tidy(&model.source);
    let how = |out: &std::path::Path| {
        if inline {
            format!(
                "the component is inline in the model file; `clonk reduce` reads a component file, so move it to its own file and run `clonk reduce THAT.toml --out {}`",
                out.display()
            )
        } else {
            format!(
                "make it with `clonk reduce {} --out {}`",
                tidy(&comp.source).display(),
                out.display()
            )
        }
    };
    let Some(path) = &comp.superelement else {
        let dir = comp
            .mesh
            .as_ref()
            .and_then(|m| m.parent().map(tidy))
            .unwrap_or_default();
        let out = dir.join(format!("{}.se.h5", comp.name));
        return Err(err(format!(
            "no `superelement` file is named, so the flexible part cannot be built; {}, and add `superelement = \"...\"` to the component",
            how(&out)
        )));
    };
    let shown = tidy(path);
    if !path.exists() {
        return Err(err(format!(
            "superelement file {} does not exist; {}",
            shown.display(),
            how(&shown)
        )));
    }
    let se = clonk_cms::io::read(path).map_err(|e| err(e.to_string()))?;
    if !se.source.hash.is_empty()
        && Some(&se.source.hash) != crate::component::fingerprint(comp).as_ref()
    {
        return Err(err(format!(
            "superelement file {} is stale: the mesh or the component file changed since it was reduced; `clonk simulate` rebuilds it, or {}",
            shown.display(),
            how(&shown)
        )));
    }
    if let Some(n) = comp.modes.count {
        if se.modes() != n {
            return Err(err(format!(
                "superelement file {} has {} modes, the component keeps {n}; reduce it again ({})",
                shown.display(),
                se.modes(),
                how(&shown)
            )));
        }
    }
    Ok((path.clone(), se))
}
