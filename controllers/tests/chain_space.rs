//! Ω's two layers on the chain model are the 2-DOF arm's: the torque a demand needs, its ratio
//! to the limits, the tip's own inertia and the damping the lag leaves equal `space`'s to 1e-12
//! at random points and demands; on the 3-DOF arm an in-plane demand at q1 = 0 needs the 2-DOF
//! arm's torques on joints 2–3 and none on axis 1.

mod common;

use common::*;
use controllers::chain::{absolute_angles, SerialChain};
use controllers::chain_space::ChainSpace;
use controllers::impedance::CartesianTarget;
use controllers::seeded::Uniform;
use controllers::space::Space;
use controllers::task_law::{TaskAxes, TaskTarget};
use controllers::{ArmModel, LinkParams};
use nalgebra::{SVector, Vector2, Vector3};

fn task(t: &CartesianTarget) -> TaskTarget<2> {
    TaskTarget {
        mass_kg: t.mass_kg,
        damping_n_s_m: t.damping_n_s_m,
        stiffness_n_m: t.stiffness_n_m,
    }
}

#[test]
fn on_the_2dof_arm_omegas_layers_are_spaces() {
    let arm = ArmModel::paper();
    let target = CartesianTarget::from_ratios(4.727, [10.0, 5.0], [1.0, 1.0], [0.5, 0.5]);
    let planar = Space::new(&arm, &target, true);
    let chain = SerialChain::dd2(&arm);
    let tt = task(&target);
    let generic = ChainSpace {
        chain: &chain,
        axes: TaskAxes::PLANAR,
        target: &tt,
        acceleration_term: true,
    };
    let mut data = chain.data();
    let mut rng = Uniform(5);
    for _ in 0..100 {
        let q = Vector2::new(rng.next(-1.5, 1.5), rng.next(0.3, 2.8));
        let v = |rng: &mut Uniform, m: f64| Vector2::new(rng.next(-m, m), rng.next(-m, m));
        let (xd, xdd, fe) = (v(&mut rng, 0.3), v(&mut rng, 2.0), v(&mut rng, 5.0));
        let th = absolute_angles(q);
        let ours = generic
            .torque(&mut data, &q, &xd, &xdd, &fe)
            .expect("regular");
        let theirs = planar.torque(th, xd, xdd, fe).expect("regular");
        let sv = generic_kappa(&chain, &q);
        close_k("torque", ours.as_slice(), theirs.as_slice(), 0.01, sv);
        let (a, b) = (
            generic
                .ratio(&mut data, &q, &xd, &xdd, &fe)
                .expect("regular"),
            planar.ratio(th, xd, xdd, fe).expect("regular"),
        );
        close_k("ratio", &[a.ratio], &[b.ratio], 0.01, sv);
        assert_eq!(a.joint, b.joint);
        let (li, lj) = (
            generic.tip_inertia_kg(&mut data, &q).expect("regular"),
            planar.tip_inertia_kg(th).expect("regular"),
        );
        close_k("Λ", li.as_slice(), lj.as_slice(), 0.01, sv * sv);
        let (zi, zj) = (
            generic
                .effective_zeta(&mut data, &q, 0.01)
                .expect("regular"),
            planar.effective_zeta(th, 0.01).expect("regular"),
        );
        close_k("ζ_eff", zi.as_slice(), zj.as_slice(), 0.01, sv * sv);
    }
}

/// κ(J) at `q` (the solves' rounding grows with it).
fn generic_kappa(chain: &SerialChain, q: &Vector2<f64>) -> f64 {
    let mut d = chain.data();
    let j = controllers::chain::tip_jacobian(chain, &mut d, q.as_slice());
    let sv = nalgebra::Matrix2::new(j[(1, 0)], j[(1, 1)], j[(2, 0)], j[(2, 1)]).singular_values();
    sv.max() / sv.min()
}

#[test]
fn on_the_3dof_arm_an_in_plane_demand_is_the_2dof_arms() {
    let arm = ArmModel::paper();
    let dd3 = SerialChain::dd3(&arm, &LinkParams::paper_link1(), 0.02);
    let dd2 = SerialChain::dd2(&arm);
    let t3 = TaskTarget {
        mass_kg: Vector3::new(0.5, 0.5, 0.5),
        damping_n_s_m: Vector3::new(5.0, 5.0, 5.0),
        stiffness_n_m: Vector3::new(20.0, 20.0, 20.0),
    };
    let t2 = TaskTarget {
        mass_kg: Vector2::new(0.5, 0.5),
        damping_n_s_m: Vector2::new(5.0, 5.0),
        stiffness_n_m: Vector2::new(20.0, 20.0),
    };
    let s3 = ChainSpace {
        chain: &dd3,
        axes: TaskAxes::SPATIAL,
        target: &t3,
        acceleration_term: true,
    };
    let s2 = ChainSpace {
        chain: &dd2,
        axes: TaskAxes::PLANAR,
        target: &t2,
        acceleration_term: true,
    };
    let (mut d3, mut d2) = (dd3.data(), dd2.data());
    let mut rng = Uniform(9);
    for _ in 0..50 {
        let (q2, q3) = (rng.next(-1.5, 1.5), rng.next(0.3, 2.8));
        let v = |rng: &mut Uniform, m: f64| (rng.next(-m, m), rng.next(-m, m));
        let ((vy, vz), (ay, az), (fy, fz)) = (v(&mut rng, 0.3), v(&mut rng, 2.0), v(&mut rng, 5.0));
        let tau3 = s3
            .torque(
                &mut d3,
                &SVector::<f64, 3>::new(0.0, q2, q3),
                &Vector3::new(0.0, vy, vz),
                &Vector3::new(0.0, ay, az),
                &Vector3::new(0.0, fy, fz),
            )
            .expect("regular");
        let tau2 = s2
            .torque(
                &mut d2,
                &Vector2::new(q2, q3),
                &Vector2::new(vy, vz),
                &Vector2::new(ay, az),
                &Vector2::new(fy, fz),
            )
            .expect("regular");
        assert!(tau3[0].abs() <= 1e-9, "axis 1 needs {} N·m", tau3[0]);
        close_k(
            "joints 2–3",
            &[tau3[1], tau3[2]],
            tau2.as_slice(),
            0.01,
            1e3,
        );
    }
}
