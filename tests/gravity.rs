//! Tree gravity against direct summation on a planet, and the tree's neighbour search
//! against brute force.

use gi::engine::Simulation;
use gi::eos::MaterialTable;
use gi::gravity::{
    direct, fmm_force_error, GravityTree, Opening, RelativeError, DEFAULT_OPENING_ANGLE,
};
use gi::ic::{generate, IcOptions, Method};
use gi::physics::Physics;
use gi::planet::{solve, PlanetSpec, EARTH_MASS_KG};
use gi::tree::Tree;
use gi_analysis::snapshot::Particles;

fn planet(n: usize) -> Particles {
    let t = MaterialTable::builtin();
    let layers = [
        (t.tillotson("iron", "test").unwrap().clone(), 0.3),
        (t.tillotson("granite", "test").unwrap().clone(), 0.7),
    ];
    let profile = solve(&PlanetSpec::isentropic(&layers, EARTH_MASS_KG))
        .unwrap()
        .profile;
    let opts = IcOptions {
        seed: 3,
        ..IcOptions::new(Method::Ballic, n)
    };
    generate(&profile, &opts).unwrap().0
}

/// |a − b| / |b| of each particle, sorted.
fn relative_errors(a: &[[f64; 3]], b: &[[f64; 3]]) -> Vec<f64> {
    let mut e: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| magnitude(&[x[0] - y[0], x[1] - y[1], x[2] - y[2]]) / magnitude(y))
        .collect();
    e.sort_by(f64::total_cmp);
    e
}

fn rms(e: &[f64]) -> f64 {
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

fn rms_relative_error(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    rms(&relative_errors(a, b))
}

fn magnitude(a: &[f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn magnitudes(a: &[[f64; 3]]) -> Vec<f64> {
    a.iter().map(magnitude).collect()
}

#[test]
fn tree_gravity_matches_direct_summation_and_improves_as_theta_falls() {
    let p = planet(10_000);
    let soft: Vec<f64> = p.smoothing_lengths_m.iter().map(|h| 0.2 * h).collect();
    let (a_ref, phi_ref) = direct(&p.positions_m, &p.masses_kg, &soft);
    let tree = Tree::build(&p.positions_m);
    let g = GravityTree::new(&tree, &p.masses_kg, &soft);
    let mut last = f64::INFINITY;
    for theta in [0.9, 0.7, 0.5, 0.3] {
        let (a, phi) = g.accelerations(theta, None);
        let err = rms_relative_error(&a, &a_ref);
        let phi_err = (phi
            .iter()
            .zip(&phi_ref)
            .map(|(x, y)| ((x - y) / y).powi(2))
            .sum::<f64>()
            / phi.len() as f64)
            .sqrt();
        println!(
            "θ = {theta}: RMS relative force error {:.4} %, potential {:.5} %",
            100.0 * err,
            100.0 * phi_err
        );
        assert!(err < last, "the error must fall as θ falls");
        last = err;
    }
    let (a, _) = g.accelerations(DEFAULT_OPENING_ANGLE, None);
    let err = rms_relative_error(&a, &a_ref);
    assert!(
        err < 0.003,
        "default θ = {DEFAULT_OPENING_ANGLE}: RMS force error {err:e}"
    );
}

#[test]
fn the_relative_error_criterion_tightens_with_its_tolerance_and_cuts_the_worst_errors() {
    let p = planet(10_000);
    let soft: Vec<f64> = p.smoothing_lengths_m.iter().map(|h| 0.5 * h).collect();
    let (a_ref, _) = direct(&p.positions_m, &p.masses_kg, &soft);
    let tree = Tree::build(&p.positions_m);
    let g = GravityTree::new(&tree, &p.masses_kg, &soft);
    let theta = 0.9;
    // The last evaluation's field, as a run has it: θ alone, then the criterion's own.
    let alone = g.accelerations(theta, None).0;
    let errors_alone = relative_errors(&alone, &a_ref);
    let worst_alone = errors_alone[errors_alone.len() - 1];
    let mut previous = magnitudes(&alone);
    let mut last = f64::INFINITY;
    let mut first = None;
    for tolerance in [1e-2, 3e-3, 1e-3] {
        let opening = |previous_m_s2: &[f64]| {
            let relative = Some(RelativeError {
                tolerance,
                previous_m_s2,
            });
            g.accelerations(Opening { theta, relative }, None).0
        };
        previous = magnitudes(&opening(&previous));
        let a = opening(&previous);
        let e = relative_errors(&a, &a_ref);
        let rms = rms(&e);
        let worst = e[e.len() - 1];
        println!(
            "θ ≤ {theta}, ε = {tolerance:e}: RMS {rms:.3e}, 99th percentile {:.3e}, worst {worst:.3e} (θ alone: RMS {:.3e}, worst {worst_alone:.3e})",
            e[e.len() * 99 / 100],
            rms_relative_error(&alone, &a_ref),
        );
        // Measured at 1e4: RMS 1.2e-3, 7.4e-4 and 4.0e-4, the worst 6.6e-3 to 2.1e-3
        // against θ alone's 4.0e-2.
        assert!(rms < last, "ε = {tolerance:e}: RMS {rms:e} after {last:e}");
        assert!(rms < tolerance, "ε = {tolerance:e}: RMS {rms:e}");
        assert!(
            worst < 0.3 * worst_alone,
            "ε = {tolerance:e}: worst {worst:e} against θ alone's {worst_alone:e}"
        );
        first.get_or_insert(rms);
        last = rms;
    }
    assert!(
        last < 0.5 * first.unwrap(),
        "a decade in ε took the RMS from {first:?} to {last:e}"
    );
    // Unknown fields (a fresh start's zeros) leave θ alone, to the bit.
    let zeros = vec![0.0; p.len()];
    let fresh = Opening {
        theta,
        relative: Some(RelativeError {
            tolerance: 1e-3,
            previous_m_s2: &zeros,
        }),
    };
    assert_eq!(g.accelerations(fresh, None).0, alone);
}

#[test]
fn a_fresh_run_under_the_relative_criterion_starts_on_the_criterions_own_forces() {
    // The first walk has no last field and opens by θ alone; the set-up walks again on that
    // field, so the first step's forces (and the potential energy the drift is measured
    // from) are the criterion's.
    let (theta, tolerance, softening_m) = (0.9, 3e-3, 2e5);
    let physics = Physics {
        hydro: false,
        opening_angle: theta,
        gravity_tolerance: Some(tolerance),
        softening_m: Some(softening_m),
        ..Physics::default()
    };
    let sim = Simulation::new(planet(3000), &MaterialTable::builtin(), physics).unwrap();
    let p = &sim.state.particles;
    let tree = Tree::build(&p.positions_m);
    let g = GravityTree::new(&tree, &p.masses_kg, &vec![softening_m; p.len()]);
    let alone = g.accelerations(theta, None).0;
    let previous_m_s2 = magnitudes(&alone);
    let relative = Some(RelativeError {
        tolerance,
        previous_m_s2: &previous_m_s2,
    });
    let criterion = g.accelerations(Opening { theta, relative }, None).0;
    assert_ne!(criterion, alone, "the criterion changes no node here");
    assert_eq!(sim.state.acc_m_s2, criterion);
}

#[test]
fn neighbour_search_matches_brute_force() {
    let p = planet(3000);
    let tree = Tree::build(&p.positions_m);
    let radius = 1.2e6;
    for i in (0..p.len()).step_by(97) {
        let x = p.positions_m[i];
        let mut found = Vec::new();
        tree.for_each_within(&x, radius, |j, _| found.push(j));
        found.sort_unstable();
        let mut brute: Vec<usize> = (0..p.len())
            .filter(|&j| {
                let y = p.positions_m[j];
                ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2))
                    < radius * radius
            })
            .collect();
        brute.sort_unstable();
        assert_eq!(found, brute, "particle {i}");
    }
    // Every leaf is small and the tree's order is a permutation.
    assert!(tree
        .nodes
        .iter()
        .filter(|n| n.is_leaf())
        .all(|n| n.end - n.start <= gi::tree::LEAF_SIZE));
    let mut order = tree.order.clone();
    order.sort_unstable();
    assert!(order.iter().enumerate().all(|(i, &j)| i == j));
}

/// Σ m a over Σ m |a|: the net force of an evaluation against the forces it sums.
fn net_force(a: &[[f64; 3]], masses: &[f64]) -> f64 {
    let mut net = [0.0; 3];
    let mut scale = 0.0;
    for (x, m) in a.iter().zip(masses) {
        for k in 0..3 {
            net[k] += m * x[k];
        }
        scale += m * magnitude(x);
    }
    magnitude(&net) / scale
}

#[test]
fn the_fast_multipole_method_matches_direct_summation_and_conserves_momentum() {
    // A planet with a moonlet of its own particles moved out beside it, so that the field
    // is lumpy and the one-sided walk's net force shows.
    let mut p = planet(10_000);
    for x in p.positions_m.iter_mut().take(500) {
        x[0] += 2.0e7;
    }
    let soft: Vec<f64> = p.smoothing_lengths_m.iter().map(|h| 0.5 * h).collect();
    let (a_ref, phi_ref) = direct(&p.positions_m, &p.masses_kg, &soft);
    let tree = Tree::build(&p.positions_m);
    let g = GravityTree::new(&tree, &p.masses_kg, &soft);
    let mut last = f64::INFINITY;
    for theta in [0.7, 0.5, 0.3] {
        let (a, phi) = g.mutual_accelerations(theta, None);
        let (a_walk, _) = g.accelerations(theta, None);
        let err = rms_relative_error(&a, &a_ref);
        let phi_err = rms_relative_error(
            &phi.iter().map(|&x| [x, 0.0, 0.0]).collect::<Vec<_>>(),
            &phi_ref.iter().map(|&x| [x, 0.0, 0.0]).collect::<Vec<_>>(),
        );
        let (net, net_walk) = (
            net_force(&a, &p.masses_kg),
            net_force(&a_walk, &p.masses_kg),
        );
        println!(
            "θ = {theta}: RMS force error {:.4} % (walk {:.4} %), potential {:.5} %, net force {net:.1e} (walk {net_walk:.1e})",
            100.0 * err,
            100.0 * rms_relative_error(&a_walk, &a_ref),
            100.0 * phi_err
        );
        assert!(err < last, "the error must fall as θ falls");
        last = err;
        // `gi cost`'s figure, over every fifth particle.
        let sampled = fmm_force_error(&p.positions_m, &p.masses_kg, &soft, theta, 2000);
        assert!(
            (sampled / err - 1.0).abs() < 0.3,
            "sampled {sampled:e}, all {err:e}"
        );
        assert!(net < 1e-14, "θ = {theta}: net force {net:e}");
        assert!(
            net_walk > 1e3 * net,
            "θ = {theta}: the walk's net force {net_walk:e}"
        );
    }
    // Active particles get the fields of a full evaluation, to the bit.
    let (all, _) = g.mutual_accelerations(0.7, None);
    let active: Vec<bool> = (0..p.len()).map(|i| i % 7 == 0).collect();
    let (some, _) = g.mutual_accelerations(0.7, Some(&active));
    for i in 0..p.len() {
        match active[i] {
            true => assert_eq!(some[i], all[i], "particle {i}"),
            false => assert_eq!(some[i], [0.0; 3], "particle {i}"),
        }
    }
}
