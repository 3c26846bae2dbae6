//! One force-and-Jacobian evaluation of a gear mesh (`GearMesh::evaluate_into`):
//! the seed-001 fourth set with contact-line stiffness, Hunt–Crossley term
//! and ramped mesh damping, on the drive flank; plus the constant-stiffness
//! lash mesh and a state inside the lash.

use clonk_gear::canonical::seed001_fourth;
use clonk_gear::{
    ContactLaw, ContactMemory, GearMesh, HelixHand, IsoMeshOptions, MeshInput, MeshOutput,
    MeshStiffness, StiffnessVariation,
};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let s = MeshStiffness::compute(&seed001_fourth()).expect("canonical pair");
    let law = ContactLaw {
        restitution: 0.7,
        reference_impact_speed: 0.02,
        mesh_damping: 3000.0,
        damping_ramp: 4e-6,
    };
    let mesh = GearMesh::from_iso(
        &s,
        &IsoMeshOptions {
            variation: StiffnessVariation::ContactLines,
            roll_phase: 0.21,
            hand: HelixHand::Right,
            law,
        },
    )
    .expect("valid mesh");
    let [r1, r2] = mesh.radius;
    let x = mesh.half_backlash + 6e-6;
    let drive = MeshInput {
        phi: [0.0464, (r1 * 0.0464 - x) / r2],
        omega: [150.0, (r1 * 150.0 - 0.03) / r2],
    };
    let lash_state = MeshInput {
        phi: [0.0464, r1 * 0.0464 / r2],
        omega: [150.0, r1 * 150.0 / r2],
    };
    let mem = ContactMemory {
        impact_speed: 0.15,
        ..ContactMemory::default()
    };
    let mut out = MeshOutput::default();
    c.bench_function("mesh_force_jacobian/iso_contact_lines/drive", |b| {
        b.iter(|| {
            mesh.evaluate_into(black_box(&drive), black_box(&mem), &mut out);
            black_box(&out);
        })
    });
    c.bench_function("mesh_force_jacobian/iso_contact_lines/in_lash", |b| {
        b.iter(|| {
            mesh.evaluate_into(black_box(&lash_state), black_box(&mem), &mut out);
            black_box(&out);
        })
    });
    let lash = GearMesh::lash_by_radii([0.02, 0.1], 2e8, 1e-4, law).expect("valid mesh");
    let lash_in = MeshInput {
        phi: [0.01, 0.02 * 0.01 / 0.1 - 6e-5 / 0.1],
        omega: [10.0, 2.0],
    };
    c.bench_function("mesh_force_jacobian/lash_by_radii/drive", |b| {
        b.iter(|| {
            lash.evaluate_into(black_box(&lash_in), black_box(&mem), &mut out);
            black_box(&out);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
