//! Interfaces on edge rings: a master node at the ring centre, tied to the
//! ring by an RBE2 (seed 001 §3.1: "a master node (in the edge centre) is
//! rigidly attached to many slave nodes (in the edge circumference)").

use clonk_fem::{Mesh, Rbe2};
use nalgebra::Vector3;

/// Adds a master node at the centroid of the nodes of group `group` and an
/// RBE2 tie from it to them; returns the master's node index. The master
/// gets the node id `max id + 1` and the group `<group>_centre`. If the
/// mesh already has an RBE2 whose slaves are exactly the group's nodes, its
/// master is returned and nothing is added.
pub fn add_ring_interface(mesh: &mut Mesh, group: &str) -> Result<usize, String> {
    let g = mesh.groups.get(group).ok_or_else(|| {
        let names: Vec<&str> = mesh.groups.keys().map(String::as_str).collect();
        format!(
            "no node group {group:?} in the mesh (groups: {})",
            names.join(", ")
        )
    })?;
    let mut nodes = g.nodes.clone();
    if nodes.is_empty() {
        return Err(format!("node group {group:?} is empty"));
    }
    nodes.sort_unstable();
    nodes.dedup();
    for t in &mesh.rbe2 {
        let mut s = t.slaves.clone();
        s.sort_unstable();
        if s == nodes {
            return Ok(t.master);
        }
    }
    let sum = nodes.iter().fold(Vector3::zeros(), |acc, &n| {
        acc + Vector3::from(mesh.nodes[n])
    });
    let centroid = sum / nodes.len() as f64;
    let master = mesh.nodes.len();
    let next_id = mesh.node_ids.iter().copied().max().unwrap_or(0) + 1;
    mesh.nodes.push(centroid.into());
    mesh.node_ids.push(next_id);
    let next_rbe = mesh.rbe2.iter().map(|t| t.id).max().unwrap_or(0) + 1;
    mesh.rbe2.push(Rbe2 {
        id: next_rbe,
        master,
        slaves: nodes,
    });
    mesh.groups.insert(
        format!("{group}_centre"),
        clonk_fem::Group {
            nodes: vec![master],
            elements: Vec::new(),
        },
    );
    Ok(master)
}
