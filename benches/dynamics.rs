//! `cargo bench -p ddarm-benches --bench dynamics`: the controller's model on the Panda (arms/panda/panda.urdf,
//! panda_link0 → panda_hand_tcp, fingers locked): the mass matrix M(q) by CRBA, inverse dynamics
//! by RNEA, and both in one call as a control tick needs them (`controllers::chain::terms`
//! computes M, h and the Jacobian together), at 64 seeded states. `benches/vs_pinocchio.sh`
//! runs this beside Pinocchio's `crba` + `rnea` on the same file, on the same machine, in one
//! run, and prints the ratio.

// criterion_group! defines a public function of its own, undocumented.
#![allow(missing_docs)]

use controllers::chain::{crba, rnea};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::path::PathBuf;

fn states(n: usize) -> Vec<[Vec<f64>; 3]> {
    let mut rng = controllers::seeded::Uniform(2028);
    (0..n)
        .map(|_| {
            let mut v = |a: f64| (0..7).map(|_| rng.next(-a, a)).collect::<Vec<f64>>();
            [v(2.5), v(3.0), v(10.0)]
        })
        .collect()
}

fn dynamics(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../arms/panda/panda.urdf");
    let chain = ddarm::input::urdf::read_chain(&path, "panda_link0", "panda_hand_tcp", 9.81)
        .expect("the Panda's URDF");
    let mut data = chain.data();
    let xs = states(64);
    let mut k = 0;
    c.bench_function("panda M(q) (CRBA)", |b| {
        b.iter(|| {
            k = (k + 1) % xs.len();
            black_box(crba(&chain, &mut data, black_box(&xs[k][0]))[(0, 0)])
        })
    });
    c.bench_function("panda RNEA(q, q̇, q̈)", |b| {
        b.iter(|| {
            k = (k + 1) % xs.len();
            let [q, qd, qdd] = &xs[k];
            black_box(rnea(&chain, &mut data, black_box(q), qd, qdd)[0])
        })
    });
    c.bench_function("panda M(q) + RNEA", |b| {
        b.iter(|| {
            k = (k + 1) % xs.len();
            let [q, qd, qdd] = &xs[k];
            let m = crba(&chain, &mut data, black_box(q))[(0, 0)];
            black_box(m + rnea(&chain, &mut data, q, qd, qdd)[0])
        })
    });
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
