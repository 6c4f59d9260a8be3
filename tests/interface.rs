//! The interface scheme (`density = "evolved"`, `sph::evolved`) at a core–mantle boundary:
//! the density on either side of an iron/granite boundary against the planet's profile,
//! against eq. 7's summation density; and a contact discontinuity in pressure equilibrium,
//! at rest and run on (the square test).

use gi::engine::Simulation;
use gi::eos::MaterialTable;
use gi::ic::quality::{self, EstimatorQuality};
use gi::ic::{generate, realise, IcOptions, Method, Refinement, RelaxFor};
use gi::kernel::Kernel;
use gi::physics::{DensityEstimate, Gravity, Physics, PressureForce};
use gi::planet::{solve, PlanetSpec, EARTH_MASS_KG};
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::{Particles, Snapshot};

#[path = "common/equilibrium.rs"]
mod equilibrium;
use equilibrium::energy_at_pressure;

fn iron_granite_profile() -> RadialProfile {
    let table = MaterialTable::builtin();
    let layers = [("iron", 0.3), ("granite", 0.7)]
        .map(|(m, f)| (table.tillotson(m, "test").unwrap().clone(), f));
    solve(&PlanetSpec::isentropic(&layers, EARTH_MASS_KG))
        .unwrap()
        .profile
}

fn iron_granite_planet(n: usize) -> (Particles, RadialProfile) {
    let profile = iron_granite_profile();
    let (p, _) = generate(&profile, &IcOptions::new(Method::Ballic, n)).unwrap();
    (p, profile)
}

/// The innermost shells of a 1e4 planet (12, 48 and 192 particles), whose kernels reach the
/// centre: HEALPix's coarsest shells cannot fill a ball, and both densities err by 3–7 %
/// there (measured at 600 s: summation −3.4, −4.0, +0.5 %; evolved +3.9, +7.0, −3.7 %)
/// unless the planet is relaxed with the profile's state held (`ic::relax`).
const CENTRAL_BALL_SHELLS: usize = 3;

/// The relaxation a 1e4 Earth's centre needs: about 30 of its shortest kernel
/// sound-crossing times H/c (99 s).
const RELAX_1E4_S: f64 = 3000.0;

/// What a two-layer planet did in its first minutes.
struct Settled {
    /// Mean ρ/ρ_model − 1 of the core's outermost and the mantle's innermost shell, at the
    /// start and at the end.
    boundary_start: [f64; 2],
    boundary_end: [f64; 2],
    /// The largest |mean ρ/ρ_model − 1| at the end over the shells inside 0.9 R outside the
    /// central ball, and that shell's radius (m).
    worst_shell: (f64, f64),
    /// The same over the central ball's shells.
    central_ball: (f64, f64),
    v_rms_m_s: f64,
    energy_change: f64,
}

/// The planet at 1e4 with its shells balanced under `density`'s own forces (and relaxed for
/// `relax_s` with the profile's state held), after `seconds` of block steps with it; the
/// densities the run's EOS read, by the initial shells (`gi ic-quality --shells-of`).
fn settle(n: usize, density: DensityEstimate, relax_s: Option<f64>, seconds: f64) -> Settled {
    let profile = iron_granite_profile();
    let table = MaterialTable::builtin();
    let physics = Physics {
        density,
        ..Physics::default()
    };
    let refine = Refinement {
        balance_forces: Some(physics),
        match_density: false,
        settle: None,
        relax: relax_s.map(|duration_s| RelaxFor {
            physics,
            duration_s,
        }),
    };
    let p = realise(
        &profile,
        &IcOptions::new(Method::Ballic, n),
        refine,
        &table,
        |_| (),
    )
    .unwrap()
    .particles;
    let snapshot = |t: f64, p: &Particles| {
        let mut snap = Snapshot::new(t, p.clone(), &table);
        snap.profile = Some(profile.clone());
        snap
    };
    let first = snapshot(0.0, &p);
    let mut sim = Simulation::new(p, &table, physics).unwrap();
    let energy = |s: &Simulation| {
        let (k, i, p) = s.state.energies();
        k + i + p
    };
    let e0 = energy(&sim);
    let shells = |s: &Simulation| {
        let snap = snapshot(s.time_s, &s.state.particles);
        quality::measure(&snap, Kernel::WendlandC2, 80, Some(&first))
            .unwrap()
            .stored
    };
    let boundary = |q: &EstimatorQuality| {
        let (inner, outer) = q.boundary_shells[0];
        [inner.delta.mean, outer.delta.mean]
    };
    let start = shells(&sim);
    while sim.time_s < seconds {
        sim.step_block_within(4, seconds - sim.time_s).unwrap();
    }
    let end = shells(&sim);
    let (k, _, _) = sim.state.energies();
    let m: f64 = sim.state.particles.masses_kg.iter().sum();
    let worst = |skip: usize, take: usize| {
        end.shells
            .iter()
            .skip(skip)
            .take(take)
            .filter(|s| s.r_m < 0.9 * profile.radius_m())
            .map(|s| (s.delta.mean.abs(), s.r_m))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    };
    Settled {
        boundary_start: boundary(&start),
        boundary_end: boundary(&end),
        worst_shell: worst(CENTRAL_BALL_SHELLS, usize::MAX),
        central_ball: worst(0, CENTRAL_BALL_SHELLS),
        v_rms_m_s: (2.0 * k / m).sqrt(),
        energy_change: (energy(&sim) - e0) / e0.abs(),
    }
}

#[test]
fn the_core_mantle_boundary_keeps_its_density_with_the_evolved_scheme() {
    let t = 600.0;
    let summed = settle(10_000, DensityEstimate::Summation, None, t);
    let evolved = settle(10_000, DensityEstimate::Evolved, None, t);
    let relaxed = settle(10_000, DensityEstimate::Evolved, Some(RELAX_1E4_S), t);
    let pc = |e: [f64; 2]| format!("core {:+.2} %, mantle {:+.2} %", 100.0 * e[0], 100.0 * e[1]);
    for (name, s) in [
        ("summation", &summed),
        ("evolved", &evolved),
        ("evolved, relaxed", &relaxed),
    ] {
        println!(
            "{name}: boundary shells at 0 s {}, at {t} s {}; worst shell {:.2} % at {:.0} km; central ball {:.2} % at {:.0} km; v_RMS {:.1} m/s, energy {:+.2e}",
            pc(s.boundary_start),
            pc(s.boundary_end),
            100.0 * s.worst_shell.0,
            s.worst_shell.1 / 1e3,
            100.0 * s.central_ball.0,
            s.central_ball.1 / 1e3,
            s.v_rms_m_s,
            s.energy_change
        );
    }
    let worst = |e: [f64; 2]| e[0].abs().max(e[1].abs());
    assert!(
        worst(evolved.boundary_start) < 1e-12,
        "the evolved density starts on the profile"
    );
    // Eq. 7 smooths the 2.6× jump over a kernel (measured: +2.5 % and +14.4 % after the
    // balancing).
    assert!(
        worst(summed.boundary_start) > 0.05,
        "{}",
        pc(summed.boundary_start)
    );
    // 2 % in every shell outside the central ball; measured at 600 s: boundary 0.43 %, worst
    // shell 0.89 %, against 15 % (the boundary) with eq. 7.
    assert!(
        worst(evolved.boundary_end) < 0.02,
        "evolved {}",
        pc(evolved.boundary_end)
    );
    assert!(
        evolved.worst_shell.0 < 0.02,
        "evolved: worst shell {:?}",
        evolved.worst_shell
    );
    assert!(
        worst(evolved.boundary_end) < 0.1 * worst(summed.boundary_end),
        "{} against {}",
        pc(evolved.boundary_end),
        pc(summed.boundary_end)
    );
    // The central ball breaks up and its evolved density drifts with the move (measured
    // 7.0 %), unless the planet was relaxed with the profile's state held (measured: the
    // central ball 0.24 %, the worst shell 0.38 %, the boundary −0.38 % and +0.13 %).
    assert!(
        evolved.central_ball.0 > 0.03,
        "evolved, not relaxed: central ball {:?}",
        evolved.central_ball
    );
    for (what, (delta, r_m)) in [
        ("central ball", relaxed.central_ball),
        ("worst shell", relaxed.worst_shell),
    ] {
        assert!(delta < 0.02, "relaxed: {what} {delta} at {r_m} m");
    }
    assert!(
        worst(relaxed.boundary_end) < 0.02,
        "relaxed {}",
        pc(relaxed.boundary_end)
    );
    // The relaxed planet rings less: measured 35.7 m/s against 70.2 m/s.
    assert!(
        relaxed.v_rms_m_s < 0.7 * evolved.v_rms_m_s,
        "v_RMS relaxed {} against {}",
        relaxed.v_rms_m_s,
        evolved.v_rms_m_s
    );
    // Measured: 70.2 m/s against 68.7 m/s.
    assert!(
        evolved.v_rms_m_s < 1.2 * summed.v_rms_m_s,
        "v_RMS {} against {}",
        evolved.v_rms_m_s,
        summed.v_rms_m_s
    );
    // Measured: −1.3e-7 (summation −1.3e-7).
    assert!(
        evolved.energy_change.abs() < 1e-5,
        "energy {:e}",
        evolved.energy_change
    );
}

/// The specific energy (J/kg) at which `eos` has pressure `p_pa` at density `rho` (bisection;
/// Tillotson's pressure rises with u at fixed ρ).
/// A cube of granite at ρ0 (half-width `inner` spacings d = 1 m) inside a cube of granite
/// at ρ0/4 (half-width `half` spacings), at one pressure (1 GPa), on one lattice (so the
/// masses differ 4×; Saitoh & Makino's square test in 3D), gravity off, evaluated at t = 0;
/// in a `periodic` box the outer cube fills it (its centre at (half, half, half) d), in open
/// space it is centred on the origin. Particle IDs are their indices. Returns the run and
/// P/(ρ0 d) (m/s², the scale of a pressure force across one spacing).
fn square(
    half: i64,
    inner: f64,
    density: DensityEstimate,
    viscosity: bool,
    periodic: bool,
) -> (Simulation, f64) {
    let table = MaterialTable::builtin();
    let granite = table.by_name("granite").unwrap();
    let eos = gi::eos::MaterialEos::new(granite).unwrap();
    let (rho0, p_pa, d) = (granite.rho0_kg_m3(), 1e9, 1.0);
    let (u_dense, u_light) = (
        energy_at_pressure(&eos, rho0, p_pa),
        energy_at_pressure(&eos, 0.25 * rho0, p_pa),
    );
    let mut p = Particles::default();
    for i in -half..half {
        for j in -half..half {
            for k in -half..half {
                let x = [i, j, k].map(|c| (c as f64 + 0.5) * d);
                let dense = x.iter().all(|c| c.abs() < inner * d);
                let rho = if dense { rho0 } else { 0.25 * rho0 };
                p.positions_m.push(match periodic {
                    true => x.map(|c| c + half as f64 * d),
                    false => x,
                });
                p.masses_kg.push(rho * d * d * d);
                p.densities_kg_m3.push(rho);
                p.internal_energies_j_kg
                    .push(if dense { u_dense } else { u_light });
            }
        }
    }
    let n = p.positions_m.len();
    p.velocities_m_s = vec![[0.0; 3]; n];
    p.pressures_pa = vec![p_pa; n];
    p.smoothing_lengths_m = vec![2.5 * d; n];
    p.ids = (0..n as u64).collect();
    p.material_ids = vec![granite.id(); n];
    let physics = Physics {
        gravity: Gravity::None,
        density,
        viscosity,
        surface_correction: false,
        periodic_box_m: periodic.then_some([2.0 * half as f64 * d; 3]),
        ..Physics::default()
    };
    (
        Simulation::new(p, &table, physics).unwrap(),
        p_pa / (rho0 * d),
    )
}

/// The mean |a| at t = 0 of the particles within two kernel radii of the inner cube's faces
/// and more than two from the outer faces, with the scale P/(ρ0 d).
fn contact_accelerations(density: DensityEstimate) -> (f64, f64) {
    let (half, inner) = (14i64, 6.0);
    let (sim, scale) = square(half, inner, density, false, false);
    let s = &sim.state;
    // The support radius of the interior (a corner particle's is larger).
    let h = s
        .particles
        .smoothing_lengths_m
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let near_contact = |x: [f64; 3]| {
        let to_face = x
            .iter()
            .map(|c| (c.abs() - inner).abs())
            .fold(f64::INFINITY, f64::min);
        let inside = x.iter().all(|c| c.abs() < inner + 2.0 * h);
        let to_outer = x
            .iter()
            .map(|c| half as f64 - c.abs())
            .fold(f64::INFINITY, f64::min);
        (to_face < 2.0 * h || inside) && to_outer > 2.0 * h
    };
    let picked: Vec<f64> = (0..s.particles.len())
        .filter(|&i| near_contact(s.particles.positions_m[i]))
        .map(|i| {
            let a = s.acc_m_s2[i];
            (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
        })
        .collect();
    (picked.iter().sum::<f64>() / picked.len() as f64, scale)
}

#[test]
fn a_contact_in_pressure_equilibrium_feels_no_pressure_force() {
    let (classic, scale) = contact_accelerations(DensityEstimate::Summation);
    let (evolved, _) = contact_accelerations(DensityEstimate::Evolved);
    println!(
        "mean |a| at the contact over P/(ρ0 d): summation {:.3e}, evolved {:.3e}",
        classic / scale,
        evolved / scale
    );
    // Eq. 7 smooths the 4× jump, so its pressures blip and the contact is pushed apart.
    assert!(classic > 0.01 * scale, "summation {classic:e}");
    // On one lattice the volumes are equal on both sides, so Σ_j V_j ∇W̄_ij vanishes by
    // symmetry: round-off (measured 4.5e-16 of the scale).
    assert!(evolved < 1e-14 * scale, "evolved {evolved:e}");
}

#[test]
fn the_interface_scheme_refuses_what_it_cannot_run() {
    let bad = [
        Physics {
            density: DensityEstimate::Evolved,
            hydro: false,
            ..Physics::default()
        },
        Physics {
            density: DensityEstimate::Evolved,
            energy: gi::physics::EnergyScheme::Isph,
            pressure_force: PressureForce::Variational,
            ..Physics::default()
        },
    ];
    for physics in bad {
        let e = physics.check().unwrap_err();
        println!("{e}");
        assert!(["density", "pressure_force"].contains(&e.key), "{e}");
    }
    // A particle with no density cannot start an evolved run, and is named.
    let (mut p, _) = iron_granite_planet(2000);
    p.densities_kg_m3[7] = 0.0;
    let physics = Physics {
        density: DensityEstimate::Evolved,
        ..Physics::default()
    };
    let e = Simulation::new(p.clone(), &MaterialTable::builtin(), physics)
        .err()
        .expect("refused");
    let text = e.to_string();
    assert!(
        text.contains(&format!("particle ID {}", p.ids[7])) && text.contains("initial density"),
        "{text}"
    );
}

/// The square test run on in a periodic box (no outer faces, so no rarefaction from them):
/// the ratio of the dense cube's corner particles' mean distance from the centre to its
/// face-centre particles' (√3 for a cube, 1 for a ball), after `crossings` sound-crossing
/// times of the dense cube, with viscosity on, global steps.
fn square_corners(density: DensityEstimate, crossings: f64) -> (f64, f64) {
    let (half, inner) = (16i64, 5.0);
    let (mut sim, _) = square(half, inner, density, true, true);
    let centre = half as f64;
    let (x0, ids0) = (&sim.state.particles.positions_m, &sim.state.particles.ids);
    let on_surface = |c: f64| ((c - centre).abs() - (inner - 0.5)).abs() < 1e-9;
    let corner: Vec<u64> = (0..x0.len())
        .filter(|&i| x0[i].iter().all(|&c| on_surface(c)))
        .map(|i| ids0[i])
        .collect();
    let face: Vec<u64> = (0..x0.len())
        .filter(|&i| {
            let x = x0[i];
            let on = x.iter().filter(|&&c| on_surface(c)).count();
            let centred = x.iter().filter(|&&c| (c - centre).abs() < 1.0).count();
            on == 1 && centred == 2
        })
        .map(|i| ids0[i])
        .collect();
    assert_eq!((corner.len(), face.len()), (8, 24));
    let ratio = |sim: &Simulation| {
        let p = &sim.state.particles;
        let index: std::collections::HashMap<u64, usize> =
            p.ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        let mean = |ids: &[u64]| {
            ids.iter()
                .map(|id| {
                    let x = p.positions_m[index[id]].map(|c| c - centre);
                    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
                })
                .sum::<f64>()
                / ids.len() as f64
        };
        mean(&corner) / mean(&face)
    };
    let start = ratio(&sim);
    // The dense cube's sound speed is the largest at t = 0.
    let c = sim
        .state
        .sound_speed_m_s
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let t_end = crossings * 2.0 * inner / c;
    while sim.time_s < t_end {
        let dt = sim.time_step().min(t_end - sim.time_s);
        sim.step(dt).unwrap();
    }
    (start, ratio(&sim))
}

#[test]
fn the_square_keeps_its_corners_with_the_evolved_density() {
    let (start, summed) = square_corners(DensityEstimate::Summation, 4.0);
    let (_, evolved) = square_corners(DensityEstimate::Evolved, 4.0);
    println!(
        "corner/face distance ratio: at 0 {start:.4}; after four crossings summation {summed:.4}, evolved {evolved:.4} ({:.1e} from the start)", start - evolved
    );
    // Measured: 1.711 at the start (√3 less the lattice's half spacing); after four
    // crossings 1.050 with eq. 7 (the corners round off) and 1.711 with the evolved density,
    // unchanged to the digit: on one lattice the volumes are equal on both sides, so no
    // particle feels a force. (In open space the rarefaction from the light cube's outer
    // faces reached the dense one after two crossings and moved it to 1.681.)
    assert!(start - summed > 0.2, "summation kept its corners: {summed}");
    assert!(
        (start - evolved).abs() < 1e-6,
        "evolved: {evolved} from {start}"
    );
}
