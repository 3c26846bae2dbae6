//! The system being assembled: the model, the multibody system so far, the
//! body of each part, and markers placed on parts (on a rigid body's frame,
//! a flexible part's floating frame, or one of its superelement nodes).

use clonk_mbd::marker::MarkerId;
use clonk_mbd::rotation::{Quat, V3};
use clonk_mbd::{FlexBodyId, System};
use clonk_model::model::{MarkerRef, Model};

use super::bodies::NODE_TOLERANCE;
use super::sensors::FrameRef;
use super::{mbd, quat_of, unsupported, v3, BuildError, PartBody};

pub(super) struct Assembly<'a> {
    pub(super) model: &'a Model,
    pub(super) sys: System,
    /// Body of each part (`None`: ground).
    pub(super) body: Vec<Option<PartBody>>,
}

impl Assembly<'_> {
    /// A marker on `part` at world point `p` with world orientation `o`
    /// (on a flexible part: on its floating frame).
    pub(super) fn marker_at(
        &mut self,
        item: &str,
        part: usize,
        p: V3,
        o: Quat,
    ) -> Result<MarkerId, BuildError> {
        match self.body[part] {
            None => Ok(self.sys.ground_marker(p, o)),
            Some(PartBody::Rigid(b)) => mbd(item, self.sys.body_marker_world(b, p, o)),
            Some(PartBody::Flexible(b)) => {
                let fb = self.sys.flexible_body(b);
                let inv = fb.orientation.inverse();
                let (pl, rl) = (inv * (p - fb.position), inv * o);
                mbd(item, self.sys.flex_frame_marker(b, pl, rl))
            }
        }
    }

    /// The superelement node a model marker sits on, if it is a marker
    /// with an `interface` on a flexible part: (body, node name).
    pub(super) fn node_of(&self, m: MarkerRef) -> Option<(FlexBodyId, String)> {
        let Some(PartBody::Flexible(b)) = self.body[m.part] else {
            return None;
        };
        let k = m.marker?;
        let iface = self.model.parts[m.part].markers[k].interface.clone()?;
        Some((b, iface))
    }

    /// A marker for the model marker `m` with world orientation `o`: on the
    /// superelement node if `m` sits on one (then at the node), else at the
    /// world point `p`. Returns the marker and its world origin.
    pub(super) fn marker_on(
        &mut self,
        item: &str,
        m: MarkerRef,
        p: V3,
        o: Quat,
    ) -> Result<(MarkerId, V3), BuildError> {
        let Some((b, node)) = self.node_of(m) else {
            return Ok((self.marker_at(item, m.part, p, o)?, p));
        };
        let part = &self.model.parts[m.part];
        let mk = &part.markers[m.marker.unwrap_or(0)];
        let fb = self.sys.flexible_body(b);
        let Some(nd) = fb.data.nodes.iter().find(|n| n.name == node) else {
            let names: Vec<&str> = fb.data.nodes.iter().map(|n| n.name.as_str()).collect();
            return Err(unsupported(
                format!("marker `{}.{}`", part.name, mk.name),
                format!(
                    "its interface `{node}` is not a node of the superelement (it has {})",
                    names.join(", ")
                ),
            ));
        };
        let off = (v3(nd.position) - v3(mk.at)).norm();
        if off > NODE_TOLERANCE {
            return Err(unsupported(
                format!("marker `{}.{}`", part.name, mk.name),
                format!(
                    "it sits on interface `{node}`, but at {:?} m, {:.3} mm from the superelement's node at {:?} m (part frame = mesh frame); move the marker",
                    mk.at,
                    1e3 * off,
                    nd.position
                ),
            ));
        }
        let pw = fb.position + fb.orientation * v3(nd.position);
        let rl = fb.orientation.inverse() * o;
        let id = mbd(item, self.sys.flex_node_marker(b, &node, rl))?;
        Ok((id, pw))
    }

    /// World position of a model marker reference.
    pub(super) fn point(&self, m: MarkerRef) -> V3 {
        v3(clonk_model::validate::marker_world(&self.model.parts, m))
    }

    /// World orientation of a model marker reference (the part's, composed
    /// with the marker's own rotation).
    pub(super) fn orientation(&self, m: MarkerRef) -> Quat {
        let part = &self.model.parts[m.part];
        let mut o = quat_of(&part.rotation);
        if let Some(k) = m.marker {
            o *= quat_of(&part.markers[k].rotation);
        }
        o
    }

    /// A marker at a model marker reference, oriented as the part.
    pub(super) fn marker_ref(&mut self, item: &str, m: MarkerRef) -> Result<MarkerId, BuildError> {
        let o = self.orientation(m);
        let p = self.point(m);
        Ok(self.marker_on(item, m, p, o)?.0)
    }

    /// Frame offsets and initial pose of a part's body.
    pub(super) fn frame(&self, b: PartBody) -> FrameRef {
        match b {
            PartBody::Rigid(b) => {
                let (q_off, v_off) = self.sys.body_offsets(b);
                let rb = self.sys.body(b);
                FrameRef {
                    q_off,
                    v_off,
                    x0: rb.position,
                    r0: rb.orientation.to_rotation_matrix().into_inner(),
                }
            }
            PartBody::Flexible(b) => {
                let (q_off, v_off) = self.sys.flexible_body_offsets(b);
                let fb = self.sys.flexible_body(b);
                FrameRef {
                    q_off,
                    v_off,
                    x0: fb.position,
                    r0: fb.orientation.to_rotation_matrix().into_inner(),
                }
            }
        }
    }
}
