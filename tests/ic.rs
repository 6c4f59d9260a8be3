//! Particle realisations: exact total mass with equal masses, cubic cells, reproducibility,
//! shell radii tuned within their bounds, and the conventional generators.

use gi::eos::MaterialTable;
use gi::ic::{
    generate, Centre, IcOptions, Method, LATTICE_CENTRE_MAX_FRACTION, LATTICE_CENTRE_MAX_SHELL,
};
use gi::planet::{solve, PlanetSpec, EARTH_MASS_KG};
use gi_analysis::profile::RadialProfile;

fn profile(layers: &[(&str, f64)]) -> RadialProfile {
    let table = MaterialTable::builtin();
    let layers: Vec<_> = layers
        .iter()
        .map(|(m, f)| (table.tillotson(m, "test").unwrap().clone(), *f))
        .collect();
    solve(&PlanetSpec::isentropic(&layers, 0.997 * EARTH_MASS_KG))
        .unwrap()
        .profile
}

fn opts(method: Method, n: usize) -> IcOptions {
    IcOptions::new(method, n)
}

#[test]
fn ballic_masses_are_equal_and_sum_exactly() {
    for layers in [vec![("granite", 1.0)], vec![("iron", 0.3), ("basalt", 0.7)]] {
        let prof = profile(&layers);
        let (p, report) = generate(&prof, &opts(Method::Ballic, 20_000)).unwrap();
        let total: f64 = p.masses_kg.iter().sum();
        assert!(
            (total / prof.mass_kg() - 1.0).abs() < 1e-12,
            "mass {total:e}"
        );
        assert!(p.masses_kg.iter().all(|&m| m == p.masses_kg[0]));
        assert!(
            (p.len() as f64 / 20_000.0 - 1.0).abs() < 0.1,
            "{} particles",
            p.len()
        );
        let ratios: Vec<f64> = report.shells.iter().map(|s| s.axial_ratio()).collect();
        let mut sorted = ratios.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        println!(
            "{layers:?}: {} particles in {} shells, axial ratio median {median:.3}, range {:.3}..{:.3}, layer mass errors {:?}",
            p.len(),
            report.shells.len(),
            sorted[0],
            sorted[sorted.len() - 1],
            report.layer_mass_error_kg
        );
        assert!((median - 1.0).abs() < 0.1, "median axial ratio {median}");
        // Shells fine enough for HEALPix's 12 n_side² quantisation to allow it (n_side ≥ 8:
        // the count steps by ≤ 25 %) have nearly cubic cells, except the one that closes a
        // layer above an interface, which must hold what is left of the layer.
        let shells = &report.shells;
        for (k, s) in shells.iter().enumerate() {
            let closes_layer = shells
                .get(k + 1)
                .is_some_and(|n| n.material_id != s.material_id);
            if s.nside >= 8 && !closes_layer {
                assert!(
                    (0.8..1.25).contains(&s.axial_ratio()),
                    "{s:?}: q = {}",
                    s.axial_ratio()
                );
            }
        }
        for (id, err) in &report.layer_mass_error_kg {
            let rows = prof.layer_rows(*id);
            let layer_mass = prof.m_kg[rows.end - 1] - prof.m_kg[rows.start];
            assert!(
                (err / layer_mass).abs() < 0.01,
                "layer {id}: mass error {err:e}"
            );
        }
        // Every particle lies inside the planet, at its shell's radius.
        let r_max = p
            .positions_m
            .iter()
            .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
            .fold(0.0, f64::max);
        assert!(r_max < prof.radius_m());
    }
}

#[test]
fn generation_is_reproducible_and_seeded() {
    let prof = profile(&[("granite", 1.0)]);
    let a = generate(&prof, &opts(Method::Ballic, 5000)).unwrap().0;
    let b = generate(&prof, &opts(Method::Ballic, 5000)).unwrap().0;
    assert_eq!(a, b);
    let mut o = opts(Method::Ballic, 5000);
    o.seed = 2;
    let c = generate(&prof, &o).unwrap().0;
    assert_ne!(a.positions_m, c.positions_m);
}

#[test]
fn central_particle_is_optional() {
    let prof = profile(&[("granite", 1.0)]);
    let mut o = opts(Method::Ballic, 5000);
    o.central_particle = true;
    let p = generate(&prof, &o).unwrap().0;
    assert_eq!(p.positions_m.iter().filter(|x| **x == [0.0; 3]).count(), 1);
    let total: f64 = p.masses_kg.iter().sum();
    assert!((total / prof.mass_kg() - 1.0).abs() < 1e-12);
}

#[test]
fn a_lattice_centre_replaces_only_the_coarsest_shells_of_the_innermost_material() {
    for layers in [
        vec![("granite", 1.0)],
        vec![("iron", 0.3), ("granite", 0.7)],
    ] {
        let prof = profile(&layers);
        let (shells, report) = generate(&prof, &opts(Method::Ballic, 20_000)).unwrap();
        let lattice_opts = IcOptions {
            centre: Centre::Lattice,
            ..opts(Method::Ballic, 20_000)
        };
        let (lattice, lattice_report) = generate(&prof, &lattice_opts).unwrap();
        assert_eq!(report.lattice_centre, None);
        // The centre's shells are the last particles; all else is the shells' planet.
        let innermost = report.shells.last().unwrap().material_id;
        let centre: Vec<_> = report
            .shells
            .iter()
            .rev()
            .take_while(|s| s.count() <= LATTICE_CENTRE_MAX_SHELL && s.material_id == innermost)
            .collect();
        let n: usize = centre.iter().map(|s| s.count()).sum();
        // At 2e4 the share of all particles does not bind.
        assert!((n as f64) < LATTICE_CENTRE_MAX_FRACTION * shells.len() as f64);
        let edge = centre.last().unwrap().r_out_m;
        let rest = shells.len() - n;
        assert!(n >= 100, "{layers:?}: {n} particles in the centre");
        assert_eq!(lattice_report.lattice_centre.map(|c| c.particles), Some(n));
        assert_eq!(lattice.len(), shells.len());
        assert_eq!(lattice.masses_kg, shells.masses_kg);
        assert_eq!(lattice.ids, shells.ids);
        assert_eq!(lattice.material_ids, shells.material_ids);
        assert_eq!(lattice.positions_m[..rest], shells.positions_m[..rest]);
        assert_ne!(lattice.positions_m[rest..], shells.positions_m[rest..]);
        // The ball fills the centre's shells' volume and has a particle at the centre.
        let r = |x: &[f64; 3]| x.iter().map(|c| c * c).sum::<f64>().sqrt();
        let spacing = (4.0 / 3.0 * std::f64::consts::PI * edge.powi(3) / n as f64).cbrt();
        let radii: Vec<f64> = lattice.positions_m[rest..].iter().map(r).collect();
        assert!(
            radii.contains(&0.0),
            "{layers:?}: no particle at the centre"
        );
        let largest = radii.iter().copied().fold(0.0, f64::max);
        assert!(
            (largest - edge).abs() < spacing,
            "{layers:?}: the ball reaches {largest} m, the shells {edge} m"
        );
        // Each particle takes the profile's state at its own radius.
        for (k, &x) in radii.iter().enumerate() {
            let state = prof.state_in_layer(x, innermost);
            assert_eq!(lattice.densities_kg_m3[rest + k], state.rho_kg_m3);
        }
    }
    // In a small planet every shell is coarse; the ball takes at most its share.
    let small = IcOptions {
        centre: Centre::Lattice,
        ..opts(Method::Ballic, 1000)
    };
    let (p, report) = generate(&profile(&[("granite", 1.0)]), &small).unwrap();
    let ball = report.lattice_centre.unwrap().particles;
    assert!(
        ball > 0 && ball as f64 <= LATTICE_CENTRE_MAX_FRACTION * p.len() as f64,
        "{ball} of {} particles",
        p.len()
    );
    let refused = IcOptions {
        centre: Centre::Lattice,
        ..opts(Method::RandomShells, 5000)
    };
    let err = generate(&profile(&[("granite", 1.0)]), &refused).unwrap_err();
    assert!(err.to_string().contains("lattice centre"), "{err}");
}

#[test]
fn lattice_and_random_shells_are_conventional_realisations() {
    let prof = profile(&[("granite", 1.0)]);
    let (lat, _) = generate(&prof, &opts(Method::Lattice, 10_000)).unwrap();
    assert!(
        (lat.len() as f64 / 10_000.0 - 1.0).abs() < 0.05,
        "{} lattice points",
        lat.len()
    );
    let total: f64 = lat.masses_kg.iter().sum();
    assert!((total / prof.mass_kg() - 1.0).abs() < 1e-12);
    let mut o = opts(Method::Lattice, 10_000);
    o.lattice_uniform_energy = true;
    let (uni, _) = generate(&prof, &o).unwrap();
    assert!(uni
        .internal_energies_j_kg
        .iter()
        .all(|&u| u == uni.internal_energies_j_kg[0]));
    let (rs, rep) = generate(&prof, &opts(Method::RandomShells, 10_000)).unwrap();
    let (bl, rep_b) = generate(&prof, &opts(Method::Ballic, 10_000)).unwrap();
    assert_eq!(rs.len(), bl.len());
    // Random shells share BALLIC's shells (BALLIC then tunes its core radii on the estimator).
    let cells = |r: &gi::ic::IcReport| -> Vec<(u32, f64, f64)> {
        r.shells
            .iter()
            .map(|s| (s.nside, s.r_in_m, s.r_out_m))
            .collect()
    };
    assert_eq!(cells(&rep), cells(&rep_b));
}

#[test]
fn ballic_radii_move_within_their_room_and_keep_shell_order() {
    let prof = profile(&[("granite", 1.0)]);
    let untuned = generate(&prof, &opts(Method::Ballic, 50_000)).unwrap().1;
    assert!(untuned.radii.is_none(), "radii are tuned only when asked");
    let tuned_opts = IcOptions {
        tune_radii: true,
        ..opts(Method::Ballic, 50_000)
    };
    let (p, report) = generate(&prof, &tuned_opts).unwrap();
    let tuning = report.radii.expect("a 5e4 planet has shells to tune");
    println!("{tuning:?}");
    // All but the core's coarse shells and the outermost few.
    assert!(
        tuning.tuned_shells + 12 >= report.shells.len(),
        "{tuning:?}"
    );
    assert!(
        tuning.scatter_after < 0.5 * tuning.scatter_before,
        "{tuning:?}"
    );
    let shells = &report.shells;
    // The mass midpoints the shells started at (their mass boundaries do not move).
    let midpoint: Vec<f64> = shells
        .iter()
        .map(|s| {
            let m = |r: f64| prof.state_in_layer(r, s.material_id).m_kg;
            prof.radius_enclosing(0.5 * (m(s.r_in_m) + m(s.r_out_m)))
        })
        .collect();
    for (k, s) in shells.iter().enumerate() {
        // Outermost first: strictly inwards.
        if let Some(inner) = shells.get(k + 1) {
            assert!(inner.r_m < s.r_m, "shells {k} and {} swapped", k + 1);
        }
        let below = midpoint[k] - midpoint.get(k + 1).copied().unwrap_or(0.0);
        let room = match k.checked_sub(1) {
            Some(o) => below.min(midpoint[o] - midpoint[k]),
            None => below,
        };
        assert!(
            (s.r_m - midpoint[k]).abs() <= gi::ic::RADII_MAX_SHIFT * room * 1.01,
            "shell {k} at {} m, mass midpoint {} m, room {room} m",
            s.r_m,
            midpoint[k]
        );
    }
    let r: Vec<f64> = p
        .positions_m
        .iter()
        .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
        .collect();
    let mut start = 0;
    for s in shells {
        let rs = &r[start..start + s.count()];
        assert!(rs
            .iter()
            .all(|&x| (x - s.r_m).abs() <= 1e-9 * s.r_m.max(1.0)));
        start += s.count();
    }
}

/// v_RMS (m/s) of a 1e4 BALLIC planet left alone (ISPH, tree gravity, the paper's free-surface
/// correction, block steps), sampled every block step up to `t_end_s`.
/// Runs `p` at rest (ISPH, the default physics otherwise) for `t_end_s`, calling `each` after
/// every step.
fn evolve(
    p: gi_analysis::snapshot::Particles,
    t_end_s: f64,
    mut each: impl FnMut(&gi::engine::Simulation),
) -> gi::engine::Simulation {
    use gi::engine::Simulation;
    use gi::physics::{EnergyScheme, Physics};
    let table = MaterialTable::builtin();
    let physics = Physics {
        energy: EnergyScheme::Isph,
        ..Physics::default()
    };
    let mut sim = Simulation::new(p, &table, physics).unwrap();
    while sim.time_s < t_end_s {
        sim.step_block_within(8, t_end_s - sim.time_s).unwrap();
        each(&sim);
    }
    sim
}

fn v_rms_history(p: gi_analysis::snapshot::Particles, t_end_s: f64) -> Vec<f64> {
    let mass: f64 = p.masses_kg.iter().sum();
    let mut v = Vec::new();
    evolve(p, t_end_s, |sim| {
        v.push((2.0 * sim.state.energies().0 / mass).sqrt())
    });
    v
}

/// The mass-weighted mean radial velocity (m/s) of the particles beyond half the largest
/// radius: the planet's breathing.
fn outer_mean_radial_velocity(p: &gi_analysis::snapshot::Particles) -> f64 {
    let r = |i: usize| p.positions_m[i].iter().map(|x| x * x).sum::<f64>().sqrt();
    let edge = (0..p.len()).map(r).fold(0.0, f64::max);
    let (mut mv, mut m) = (0.0, 0.0);
    for i in (0..p.len()).filter(|&i| r(i) > 0.5 * edge) {
        let (x, v) = (p.positions_m[i], p.velocities_m_s[i]);
        mv += p.masses_kg[i] * (x[0] * v[0] + x[1] * v[1] + x[2] * v[2]) / r(i);
        m += p.masses_kg[i];
    }
    mv / m
}

#[test]
fn balanced_shell_forces_give_a_quieter_start() {
    // Shells at their mass midpoints feel a net radial force (up to several g in the core's
    // 12-particle shells); moving them until the engine's force vanishes removes the first
    // kick of an equilibrium run.
    let prof = profile(&[("granite", 1.0)]);
    let table = MaterialTable::builtin();
    let (plain, _) = generate(&prof, &opts(Method::Ballic, 10_000)).unwrap();
    let (mut balanced, mut report) = generate(&prof, &opts(Method::Ballic, 10_000)).unwrap();
    let b = gi::ic::balance_forces(
        &prof,
        &mut balanced,
        &mut report,
        &table,
        gi::physics::Physics::default(),
    )
    .unwrap();
    println!("{b:?}");
    assert!(b.rms_after < 0.2 * b.rms_before, "{b:?}");
    assert!(b.max_after < 0.5 * b.max_before, "{b:?}");
    // Mass and particles untouched; shells keep their order.
    assert_eq!(balanced.masses_kg, plain.masses_kg);
    assert!(report.shells.windows(2).all(|w| w[1].r_m < w[0].r_m));
    let peak = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let (v0, v1) = (v_rms_history(plain, 150.0), v_rms_history(balanced, 150.0));
    println!(
        "v_RMS peak over 150 s: mass midpoints {:.1} m/s, balanced {:.1} m/s",
        peak(&v0),
        peak(&v1)
    );
    assert!(
        peak(&v1) < 0.8 * peak(&v0),
        "{} against {}",
        peak(&v1),
        peak(&v0)
    );
}

#[test]
fn settling_takes_out_the_breathing_mode_a_balanced_planet_falls_into() {
    // The SPH planet's equilibrium is a few kilometres more compact than the model's, so a
    // balanced planet still feels ⟨a_r⟩ ≈ −1 % g and contracts into its fundamental radial
    // mode; the settling's coarse step solves for that displacement.
    let prof = profile(&[("granite", 1.0)]);
    let table = MaterialTable::builtin();
    let physics = gi::physics::Physics::default();
    let (plain, _) = generate(&prof, &opts(Method::Ballic, 10_000)).unwrap();
    let (mut balanced, mut report) = generate(&prof, &opts(Method::Ballic, 10_000)).unwrap();
    gi::ic::balance_forces(&prof, &mut balanced, &mut report, &table, physics).unwrap();
    let mut settled = plain.clone();
    let s = gi::ic::settle(
        &prof,
        &mut settled,
        &table,
        physics,
        gi::ic::SETTLE_ITERATIONS,
    )
    .unwrap();
    println!("{s:?}");
    let (first, last) = (s.residual_m_s[0], *s.residual_m_s.last().unwrap());
    assert_eq!(s.residual_m_s.len(), gi::ic::SETTLE_ITERATIONS + 1);
    assert!(last < 0.3 * first, "RMS |a| H/c {first} -> {last} m/s");
    let largest = s.coarse_step_m.iter().copied().fold(0.0, f64::max);
    assert!(
        *s.coarse_step_m.last().unwrap() < 0.02 * largest,
        "coarse steps {:?} m",
        s.coarse_step_m
    );
    // Masses, IDs, materials and order untouched.
    assert_eq!(settled.ids, plain.ids);
    assert_eq!(settled.masses_kg, plain.masses_kg);
    assert_eq!(settled.material_ids, plain.material_ids);
    let breathing = |p| outer_mean_radial_velocity(&evolve(p, 300.0, |_| ()).state.particles);
    let (b, q) = (breathing(balanced), breathing(settled));
    println!("outer half's mean v_r at 300 s: balanced {b:.1} m/s, settled {q:.1} m/s");
    assert!(b < -5.0, "the balanced planet contracts: {b} m/s");
    assert!(
        q.abs() < 0.3 * b.abs(),
        "settled {q} against balanced {b} m/s"
    );
}

#[test]
fn a_settled_lattice_centre_holds_where_the_centres_shells_fall_in() {
    // The innermost HEALPix shells (12 to 192 particles) are too coarse to be spheres; even
    // settled, they fall into the centre within minutes. A close-packed ball does not.
    let prof = profile(&[("granite", 1.0)]);
    let table = MaterialTable::builtin();
    let physics = gi::physics::Physics::default();
    let inner_speed = |centre: Centre| {
        let o = IcOptions {
            centre,
            ..opts(Method::Ballic, 10_000)
        };
        let mut p = generate(&prof, &o).unwrap().0;
        gi::ic::settle(&prof, &mut p, &table, physics, gi::ic::SETTLE_ITERATIONS).unwrap();
        let r = |x: &[f64; 3]| x.iter().map(|c| c * c).sum::<f64>().sqrt();
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by(|&a, &b| r(&p.positions_m[a]).total_cmp(&r(&p.positions_m[b])));
        let inner: std::collections::HashSet<u64> =
            order[..250].iter().map(|&i| p.ids[i]).collect();
        let q = evolve(p, 300.0, |_| ()).state.particles;
        let v2: Vec<f64> = (0..q.len())
            .filter(|&i| inner.contains(&q.ids[i]))
            .map(|i| q.velocities_m_s[i].iter().map(|v| v * v).sum())
            .collect();
        (v2.iter().sum::<f64>() / v2.len() as f64).sqrt()
    };
    let (shells, lattice) = (inner_speed(Centre::Shells), inner_speed(Centre::Lattice));
    println!("RMS speed of the innermost 250 particles at 300 s: shells {shells:.1} m/s, lattice {lattice:.1} m/s");
    assert!(
        lattice < 0.6 * shells,
        "lattice {lattice} against shells {shells} m/s"
    );
}

#[test]
fn matched_density_is_quiet_inside_and_keeps_layers_and_surface() {
    for layers in [vec![("granite", 1.0)], vec![("iron", 0.3), ("basalt", 0.7)]] {
        let prof = profile(&layers);
        let (plain, _) = generate(&prof, &opts(Method::Ballic, 10_000)).unwrap();
        let mut matched = plain.clone();
        let mut calls = 0;
        let m = gi::ic::match_density(&prof, &mut matched, |_, _| calls += 1).unwrap();
        println!("{layers:?}: {m:?}");
        assert_eq!(calls, m.iterations + m.rejected);
        assert!(m.std_after < 0.25 * m.std_before, "{m:?}");
        assert!(m.max_after < 0.5 * m.max_before, "{m:?}");
        // Masses, IDs and materials untouched.
        assert_eq!(matched.masses_kg, plain.masses_kg);
        assert_eq!(matched.ids, plain.ids);
        assert_eq!(matched.material_ids, plain.material_ids);
        let radius = |x: &[f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let r_max = plain.positions_m.iter().map(radius).fold(0.0, f64::max);
        for i in 0..matched.len() {
            let (r0, r1) = (
                radius(&plain.positions_m[i]),
                radius(&matched.positions_m[i]),
            );
            let id = matched.material_ids[i];
            let rows = prof.layer_rows(id);
            let (lo, hi) = (prof.r_m[rows.start], prof.r_m[rows.end - 1]);
            assert!(
                (lo..=hi).contains(&r1),
                "particle {i} of material {id} left its layer: r = {r1} outside {lo}..{hi}"
            );
            // The outermost shell lies in the surface's kernels: it moves along the surface.
            if r0 == r_max {
                assert!(
                    (r1 / r0 - 1.0).abs() < 1e-12,
                    "outer particle {i}: {r0} → {r1}"
                );
            }
            // The state follows the profile at the new radius.
            let s = prof.state_in_layer(r1, id);
            assert_eq!(matched.internal_energies_j_kg[i], s.u_j_kg);
            assert_eq!(matched.densities_kg_m3[i], s.rho_kg_m3);
        }
        let moved = (0..matched.len())
            .filter(|&i| matched.positions_m[i] != plain.positions_m[i])
            .count();
        assert!(moved > matched.len() / 2, "only {moved} particles moved");
    }
}
