//! Temporary (not committed): dumps every load result for a before/after diff.
use std::path::{Path, PathBuf};

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn dump() {
    let tag = std::env::var("DUMP_TAG").unwrap();
    let out = PathBuf::from(format!("/tmp/model-tidy/dump_{tag}"));
    std::fs::create_dir_all(&out).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut all = Vec::new();
    for d in [
        "crates/model/tests/broken",
        "crates/model/tests/models",
        "models",
    ] {
        all.extend(files(&root.join(d)));
    }
    all.extend(files(Path::new("/tmp/model-tidy/extra")));
    for f in &all {
        let name = f.to_string_lossy().replace('/', "_");
        let mut s = String::new();
        s += &format!("load: {:#?}\n", clonk_model::load(f));
        s += &format!("load_component: {:#?}\n", clonk_model::load_component(f));
        s += &format!("load_gear_pair: {:#?}\n", clonk_model::load_gear_pair(f));
        std::fs::write(out.join(name), s).unwrap();
    }
    // The inertia check on a spread of tensors.
    let mut s = String::new();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..20000 {
        let d = [rnd().abs(), rnd().abs(), rnd().abs()];
        let o = [0.5 * rnd(), 0.5 * rnd(), 0.5 * rnd()];
        let i = [[d[0], o[0], o[1]], [o[0], d[1], o[2]], [o[1], o[2], d[2]]];
        s += &format!("{:?}\n", clonk_model::validate::check_inertia(&i).is_ok());
    }
    for i in [
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0]],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0000001]],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1e-300]],
        [[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 2.0]],
        [[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 2.0]],
        [[1.5, 0.5, 0.0], [0.5, 1.5, 0.0], [0.0, 0.0, 3.0]],
        [[3.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 3.0]],
        [
            [1.37e-4, 0.0, 0.0],
            [0.0, 7.68e-5, 0.0],
            [0.0, 0.0, 7.68e-5],
        ],
    ] {
        s += &format!("{:?}\n", clonk_model::validate::check_inertia(&i));
    }
    // Rotated tensors near the two boundaries (triangle, positivity).
    for _ in 0..4000 {
        let k = [rnd(), rnd(), rnd()];
        let n = (k[0] * k[0] + k[1] * k[1] + k[2] * k[2]).sqrt();
        let k = [k[0] / n, k[1] / n, k[2] / n];
        let ang = 3.0 * rnd();
        let (sn, c) = ang.sin_cos();
        let v = 1.0 - c;
        let r = [
            [
                c + k[0] * k[0] * v,
                k[0] * k[1] * v - k[2] * sn,
                k[0] * k[2] * v + k[1] * sn,
            ],
            [
                k[1] * k[0] * v + k[2] * sn,
                c + k[1] * k[1] * v,
                k[1] * k[2] * v - k[0] * sn,
            ],
            [
                k[2] * k[0] * v - k[1] * sn,
                k[2] * k[1] * v + k[0] * sn,
                c + k[2] * k[2] * v,
            ],
        ];
        let a = rnd().abs() + 0.01;
        let b = rnd().abs() + 0.01;
        for rel in [0.0, 1e-12, -1e-12, 1e-10, -1e-10, 1e-8, -1e-8, 1e-6, -1e-6] {
            for p in [
                [a, b, (a + b) * (1.0 + rel)],
                [rel * a, a, a],
                [rel * a, a, b],
            ] {
                let mut i = [[0.0; 3]; 3];
                for x in 0..3 {
                    for y in 0..3 {
                        i[x][y] = (0..3).map(|q| r[x][q] * p[q] * r[y][q]).sum();
                    }
                }
                let ok = clonk_model::validate::check_inertia(&i).is_ok();
                s += &format!("{rel:e} {ok}\n");
            }
        }
    }
    std::fs::write(out.join("inertia.txt"), s).unwrap();
}
