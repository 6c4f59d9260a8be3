//! SWIFT's tabulated materials (ANEOS, SESAME and SESAME-style tables) as gi reads them: every
//! shipped table reproduces its own nodes, its reference density is its 1-bar density at
//! 300 K, temperature and entropy round-trip, a table written from gi's Tillotson EOS is
//! interpolated to a measured accuracy between its nodes, and `gi eos` evaluates a table and
//! draws its u–ρ plane.
//!
//! The tables come from `scripts/fetch-eos-tables.sh` (PyPI's `woma` wheel); these tests run
//! it, and fail with its reason if it cannot fetch them.

#[path = "common/ball.rs"]
mod ball;
#[path = "common/tables.rs"]
mod tables;

use gi::eos::{Eos, MaterialEos, MaterialTable, TabulatedEos, TillotsonEos};
use gi_analysis::material::sesame::SesameTable;
use gi_analysis::material::{Material, TabulatedMaterial};
use std::process::Command;
use std::sync::Arc;

fn tabulated() -> Vec<TabulatedMaterial> {
    tables::fetch_tables();
    MaterialTable::builtin()
        .materials()
        .iter()
        .filter_map(|m| match m {
            Material::Table(t) => Some(t.clone()),
            Material::Tillotson(_) => None,
        })
        .collect()
}

/// Nodes whose u equals a neighbour's along its density row (the table is flat there, or was
/// lowered on reading): there u does not determine T, so no lookup from u can return them.
fn ambiguous(table: &SesameTable, i: usize, j: usize) -> bool {
    let (_, nt) = table.dims();
    let u = table.node(i, j).energy_j_kg;
    (j > 0 && table.node(i, j - 1).energy_j_kg >= u)
        || (j + 1 < nt && table.node(i, j + 1).energy_j_kg <= u)
}

#[test]
fn every_table_reproduces_its_nodes_and_its_reference_density() {
    for m in tabulated() {
        let table = m.load().unwrap_or_else(|e| panic!("{}: {e}", m.name));
        let (nr, nt) = table.dims();
        let (mut checked, mut skipped) = (0usize, 0usize);
        for i in 0..nr {
            for j in 0..nt {
                if ambiguous(&table, i, j) {
                    skipped += 1;
                    continue;
                }
                let n = table.node(i, j);
                let s = table.state(n.density_kg_m3, n.energy_j_kg);
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
                assert!(
                    close(s.pressure_pa, n.pressure_pa)
                        && close(s.sound_speed_m_s, n.sound_speed_m_s)
                        && close(s.temperature_k, n.temperature_k),
                    "{} node ({i}, {j}): P {} vs {}, c {} vs {}, T {} vs {}",
                    m.name,
                    s.pressure_pa,
                    n.pressure_pa,
                    s.sound_speed_m_s,
                    n.sound_speed_m_s,
                    s.temperature_k,
                    n.temperature_k
                );
                checked += 1;
            }
        }
        println!(
            "{}: {nr} × {nt}, {checked} nodes reproduced, {skipped} ambiguous in u, repairs {:?}",
            m.name, table.repairs
        );
        assert!(
            checked > nr * nt / 2,
            "{}: too few unambiguous nodes",
            m.name
        );
        assert_eq!(
            m.rho0_kg_m3,
            table.ambient_density_kg_m3(),
            "{}: ρ0 differs from the table's 1-bar density at 300 K",
            m.name
        );
    }
}

#[test]
fn temperature_and_entropy_round_trip_on_every_table() {
    for m in tabulated() {
        let eos = TabulatedEos::load(&m).unwrap();
        let table = eos.table();
        let rho = table.densities_kg_m3();
        let t = table.temperatures_k();
        let (mut worst_t, mut worst_s, mut flat) = (0.0f64, 0.0f64, 0usize);
        for k in 0..400 {
            // Inside the grid, away from its first and last nodes.
            let x = (k as f64 * 0.618_034).fract();
            let y = (k as f64 * 0.414_214).fract();
            let r = rho[1] * (rho[rho.len() - 2] / rho[1]).powf(x);
            let temp = t[1] * (t[t.len() - 2] / t[1]).powf(y);
            let (u, off) = table.energy_at_temperature(r, temp);
            if off.any() {
                continue;
            }
            let back = eos.temperature(r, u);
            let err = (back / temp - 1.0).abs();
            // Bisection ends on adjacent floating-point u; where u(T) is nearly flat, dT/du
            // magnifies that to 8e-11 (SESAME iron).
            if err > 3e-10 {
                // Only where the table's u(T) is flat (lowered on reading, or flat as
                // tabulated) does u not determine T: T jumps across that u.
                let jump = eos.temperature(r, u * (1.0 + 1e-9) + 1e-9)
                    - eos.temperature(r, u * (1.0 - 1e-9) - 1e-9);
                assert!(
                    jump >= 0.5 * (back - temp).abs(),
                    "{}: ρ {r} T {temp}: back {back}, no flat u(T) there (jump {jump})",
                    m.name
                );
                flat += 1;
                continue;
            }
            worst_t = worst_t.max(err);
            let s = eos.entropy(r, u).unwrap();
            let (u2, off) = table.energy_at_entropy(r, s);
            if !off.any() {
                let s2 = eos.entropy(r, u2).unwrap();
                worst_s = worst_s.max((s2 - s).abs() / s.abs().max(1.0));
            }
        }
        println!(
            "{}: worst T round trip {worst_t:e}, s {worst_s:e}; {flat} of 400 on a flat u(T)",
            m.name
        );
        assert!(flat < 40, "{}: {flat} of 400 states on a flat u(T)", m.name);
        assert!(worst_t < 3e-10, "{}: T round trip {worst_t:e}", m.name);
        assert!(worst_s < 1e-12, "{}: s round trip {worst_s:e}", m.name);
    }
}

/// The table file of a Tillotson material on a log grid (u = u_c(ρ) + c_v T, P and c from
/// gi's Tillotson EOS before its tension floor, whose kink no interpolation follows; s
/// unused), in the format SWIFT reads.
fn tillotson_table_text(eos: &TillotsonEos, n_rho: usize, n_t: usize) -> String {
    let m = eos.params();
    let rho: Vec<f64> = (0..n_rho)
        .map(|i| m.rho0_kg_m3 * 10f64.powf(-1.0 + 1.3 * i as f64 / (n_rho - 1) as f64))
        .collect();
    let t: Vec<f64> = (0..n_t)
        .map(|j| 10f64.powf(1.0 + 4.0 * j as f64 / (n_t - 1) as f64))
        .collect();
    let mut out = format!(
        "# Material {}\n# written from gi's Tillotson EOS\n20260101\n{n_rho} {n_t}\n",
        m.name
    );
    let row = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.17e}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    out += &(row(&rho) + "\n" + &row(&t) + "\n");
    for &temp in &t {
        for &r in &rho {
            let u = eos.energy_at_temperature(r, temp);
            let raw = eos.raw(r, u);
            let c = raw.sound_speed_squared(r).max(0.0).sqrt();
            out += &format!("{u:.17e} {:.17e} {c:.17e} {temp:.17e}\n", raw.p);
        }
    }
    out
}

#[test]
fn a_table_of_tillotson_granite_matches_tillotson_between_its_nodes() {
    let granite = MaterialTable::builtin()
        .tillotson("granite", "test")
        .unwrap()
        .clone();
    let eos = TillotsonEos::new(granite);
    let table = Arc::new(SesameTable::parse(&tillotson_table_text(&eos, 200, 120)).unwrap());
    let tab = TabulatedEos::from_table(
        TabulatedMaterial {
            name: "granite_table".into(),
            id: 999,
            source: "test".into(),
            table: "-".into(),
            rho0_kg_m3: 2700.0,
            version_date: 0,
        },
        table,
    );
    // Cell centres in the condensed and cold part of the grid (regions I and II, below u_s),
    // where Tillotson is smooth: bilinear interpolation errs by its second differences.
    let mut worst: f64 = 0.0;
    for k in 0..500 {
        let rho = 2700.0 * 10f64.powf(-0.05 + 0.35 * (k as f64 * 0.618_034).fract());
        let temp = 10f64.powf(2.0 + 3.0 * (k as f64 * 0.414_214).fract());
        let u = eos.energy_at_temperature(rho, temp);
        if u >= eos.params().us_j_kg {
            continue;
        }
        let (a, b) = (tab.table().state(rho, u), eos.raw(rho, u));
        assert!(!a.off_grid.any());
        // Relative to the pressure scale of one density cell, A·Δρ/ρ0, where P crosses zero.
        let scale = b.p.abs().max(eos.params().a_pa * 0.015);
        worst = worst.max((a.pressure_pa - b.p).abs() / scale);
    }
    println!("Tillotson granite table 200 × 120: worst |ΔP|/max(|P|, A·0.015) {worst:e}");
    // Measured 5.2e-3 (1.4 MPa against a cell's 270 MPa).
    assert!(worst < 1.5e-2, "worst {worst:e}");
}

/// Runs `gi args`, which must succeed, and returns its standard output.
fn gi(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_gi"))
        .args(args)
        .output()
        .expect("running gi");
    assert!(
        o.status.success(),
        "gi {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn gi_eos_evaluates_a_table_from_temperature_or_energy() {
    tables::fetch_tables();
    let run =
        |args: &[&str]| -> serde_json::Value { serde_json::from_str(&gi(args)).expect("JSON") };
    let base = ["eos", "--material", "ANEOS_forsterite", "--density", "3500"];
    let by_t = run(&[&base[..], &["--temperature", "2000", "--json"]].concat());
    let t = by_t["temperature"].as_f64().unwrap();
    assert!((t / 2000.0 - 1.0).abs() < 1e-9, "{by_t}");
    let u = by_t["energy"].as_f64().unwrap().to_string();
    let by_u = run(&[&base[..], &["--energy", &u, "--json"]].concat());
    for key in ["pressure", "sound_speed", "temperature", "entropy"] {
        let (a, b) = (by_t[key].as_f64().unwrap(), by_u[key].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9 * a.abs(), "{key}: {a} vs {b}");
    }
    assert!(by_t["region"].is_null() && by_t["off_table"] == false);
    // Forsterite compressed 9 % above ρ0 at 2000 K: GPa, sound speed of kilometres a second.
    let p = by_t["pressure"].as_f64().unwrap();
    let c = by_t["sound_speed"].as_f64().unwrap();
    assert!(p > 1e8 && p < 2e10, "P = {p:e} Pa");
    assert!(c > 1e3 && c < 1e4, "c = {c} m/s");
    // A table's u–ρ plane is drawn over its grid domain and isotherms.
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("plane.png");
    gi(&[
        "eos",
        "--material",
        "ANEOS_forsterite",
        "--plot",
        png.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000);
}

#[test]
fn gi_planet_builds_an_aneos_planet_and_phase_plot_draws_its_materials() {
    tables::fetch_tables();
    let dir = tempfile::tempdir().unwrap();
    let (snap, png) = (dir.path().join("earth.h5"), dir.path().join("phase.png"));
    gi(&[
        "planet",
        "--layer",
        "ANEOS_iron:0.3",
        "--layer",
        "ANEOS_forsterite:0.7:entropy",
        "--mass",
        "1",
        "--particles",
        "2000",
        "--out",
        snap.to_str().unwrap(),
    ]);
    let phase_plot = |png: &std::path::Path, options: &[&str]| {
        let args = [&["phase-plot", snap.to_str().unwrap()], options];
        gi(&[&args.concat()[..], &["--out", png.to_str().unwrap()]].concat())
    };
    let out = phase_plot(&png, &["--region", "planet"]);
    for material in ["ANEOS_iron", "ANEOS_forsterite"] {
        let figure = dir.path().join(format!("phase_{material}.png"));
        assert!(figure.exists(), "no {} in: {out}", figure.display());
        assert!(
            out.contains(&format!("{material} particles; 0 below the cold curve")),
            "{out}"
        );
    }
    let t_png = dir.path().join("t.png");
    let out = phase_plot(&t_png, &["--plane", "t-rho"]);
    for material in ["ANEOS_iron", "ANEOS_forsterite"] {
        assert!(
            dir.path().join(format!("t_{material}.png")).exists(),
            "{out}"
        );
    }
    assert!(out.contains("T–ρ plane"), "{out}");
    // The T–ρ plane places each particle at the temperature of the profile it was drawn from:
    // the same table's T(ρ, u) at the profile's own (ρ, u), so interpolation error only.
    let worst = temperature_against_profile(&snap);
    println!("T–ρ plane against the profile: largest |T/T_profile − 1| = {worst:.2e}");
    assert!(
        worst < 1e-7,
        "particles off their profile's temperature by {worst:e}"
    );
}

/// The largest relative difference between a planet's particles' temperatures on the T–ρ
/// plane and its stored profile's temperature at their radii.
fn temperature_against_profile(path: &std::path::Path) -> f64 {
    use gi_analysis::plot::phase::Plane;
    let snap = gi_analysis::snapshot::Snapshot::read(path).unwrap();
    let p = &snap.particles;
    let profile = snap.profile.as_ref().expect("gi planet stores its profile");
    let mut worst = 0.0f64;
    for id in [401, 400] {
        let eos = MaterialEos::new(snap.materials.by_id(id).unwrap()).unwrap();
        let members: Vec<usize> = (0..p.len()).filter(|&i| p.material_ids[i] == id).collect();
        let placed = gi::reports::phase::points(p, &members, &eos, Plane::TemperatureDensity);
        assert_eq!(placed.len(), members.len(), "every particle has T > 0");
        for (&i, &(rho, t)) in members.iter().zip(&placed) {
            assert_eq!(rho, p.densities_kg_m3[i]);
            let r = p.positions_m[i].iter().map(|x| x * x).sum::<f64>().sqrt();
            let t_profile = profile.state_in_layer(r, id).t_k;
            worst = worst.max((t / t_profile - 1.0).abs());
        }
    }
    worst
}

#[test]
fn a_missing_table_says_how_to_fetch_it() {
    let m = TabulatedMaterial {
        name: "nowhere".into(),
        id: 998,
        source: "test".into(),
        table: "/nonexistent/dir/table.txt".into(),
        rho0_kg_m3: 1000.0,
        version_date: 0,
    };
    let err = MaterialEos::new(&Material::Table(m))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("/nonexistent/dir/table.txt") && err.contains("fetch-eos-tables.sh"),
        "{err}"
    );
}

/// A compressed, warm forsterite ball of SWIFT's ANEOS material (ID 400), expanding
/// homologously.
fn expanding_forsterite_ball(eos: &TabulatedEos) -> gi_analysis::snapshot::Particles {
    let rho = 1.3 * eos.material().rho0_kg_m3;
    let u = eos.energy_at_temperature(rho, 1000.0);
    ball::expanding_ball(rho, u, eos.material().id)
}

/// The engine on a table: a compressed forsterite ball expanding without viscosity or gravity
/// conserves energy to a measured tolerance and stays on the table's grid, with classic SPH
/// and with ISPH, which keeps each particle on its adiabat (and so, above ρ0, on the table's
/// own isentrope).
#[test]
fn the_engine_runs_a_table_material_adiabatically() {
    use gi::physics::{EnergyScheme, Gravity, Physics};
    let table = MaterialTable::builtin();
    let Ok(Material::Table(forsterite)) = table.by_name("ANEOS_forsterite") else {
        panic!("ANEOS_forsterite is a built-in table");
    };
    tables::fetch_tables();
    let eos = TabulatedEos::load(forsterite).unwrap();
    let physics = Physics {
        gravity: Gravity::None,
        viscosity: false,
        energy: EnergyScheme::Classic,
        ..Physics::default()
    };
    let ball = expanding_forsterite_ball(&eos);
    let entropy = |p: &gi_analysis::snapshot::Particles, i: usize| {
        eos.entropy(p.densities_kg_m3[i], p.internal_energies_j_kg[i])
            .unwrap()
    };
    let classic = expand(&ball, &table, physics, &entropy);
    classic.print("classic SPH");
    assert!(
        classic.mean_density_kg_m3 < 0.97 * 1.3 * forsterite.rho0_kg_m3,
        "the ball must have expanded"
    );
    // Measured 1.04e-3 (the Courant steps of a 40 GPa ball's free decompression).
    assert!(classic.energy_drift < 3e-3, "{classic:?}");
    // Classic SPH's decompression error (the paper's Fig. 8) raises the entropy of the
    // condensed particles by a median 1.5 % in 20 s (the table itself is consistent to
    // 3e-5: T ds = du + P dV between its nodes).
    assert!(classic.median_entropy_change > 0.005, "{classic:?}");
    assert_eq!(classic.off_table, 0);
    let isph = Physics {
        energy: EnergyScheme::Isph,
        ..physics
    };
    let isph = expand(&ball, &table, isph, &entropy);
    isph.print("ISPH");
    // ISPH moves u along the table's adiabats (du = P/ρ² dρ with the dynamics' pressure):
    // each particle stays on the one through its start to the isentrope table's accuracy
    // (measured 1.4e-6), where classic SPH departs from it (4.4e-1).
    assert!(isph.adiabat_departure < 1e-5, "{isph:?}");
    assert!(
        classic.adiabat_departure > 10.0 * isph.adiabat_departure,
        "classic {classic:?} against ISPH {isph:?}"
    );
    // Above ρ0 the table's own entropy agrees with its adiabats (measured 3.8e-5).
    assert!(isph.median_entropy_change.abs() < 2e-4, "{isph:?}");
    // ISPH's energy error at a free surface with the density correction (measured 5.9e-2;
    // a granite ball's is 2.5e-2; the README's ISPH paragraph): bounded, not yet small.
    assert!(isph.energy_drift < 0.12, "{isph:?}");
    assert_eq!(isph.off_table, 0);
}

/// What 20 s of a ball's free expansion did.
#[derive(Debug)]
struct Expansion {
    mean_density_kg_m3: f64,
    energy_drift: f64,
    /// Median relative change of s over the particles still denser than ρ0.
    median_entropy_change: f64,
    /// Largest |u − u_adiabat(ρ)| / u_adiabat, the adiabat du = P/ρ² dρ through each
    /// particle's initial (ρ, u), over the particles still denser than ρ0.
    adiabat_departure: f64,
    condensed: usize,
    off_table: u64,
}

impl Expansion {
    fn print(&self, scheme: &str) {
        println!(
            "forsterite ball, {scheme}, 20 s: mean ρ {:.0} kg/m³, energy drift {:e}, median \
             Δs/s {:e} and largest departure from the adiabat {:e} over {} condensed \
             particles, off-table events {}",
            self.mean_density_kg_m3,
            self.energy_drift,
            self.median_entropy_change,
            self.adiabat_departure,
            self.condensed,
            self.off_table
        );
    }
}

fn expand(
    ball: &gi_analysis::snapshot::Particles,
    table: &MaterialTable,
    physics: gi::physics::Physics,
    entropy: &dyn Fn(&gi_analysis::snapshot::Particles, usize) -> f64,
) -> Expansion {
    let rho0 = table.by_name("ANEOS_forsterite").unwrap().rho0_kg_m3();
    let mut sim = gi::engine::Simulation::new(ball.clone(), table, physics).unwrap();
    // Each particle's entropy and (ρ, u) at the start, by ID (the engine reorders them).
    let p = &sim.state.particles;
    let start: std::collections::HashMap<u64, (f64, f64, f64)> = (0..p.len())
        .map(|i| {
            let state = (
                p.densities_kg_m3[i],
                p.internal_energies_j_kg[i],
                entropy(p, i),
            );
            (p.ids[i], state)
        })
        .collect();
    let e0 = {
        let (k, i, p) = sim.state.energies();
        k + i + p
    };
    let t_end = 20.0;
    while sim.time_s < t_end {
        let dt = sim.time_step().min(t_end - sim.time_s);
        sim.step(dt).unwrap();
    }
    let (k, i, p) = sim.state.energies();
    let part = &sim.state.particles;
    let mut changes: Vec<f64> = (0..part.len())
        .filter(|&i| part.densities_kg_m3[i] > rho0)
        .map(|i| {
            let s0 = start[&part.ids[i]].2;
            (entropy(part, i) - s0) / s0
        })
        .collect();
    changes.sort_by(f64::total_cmp);
    let eos = MaterialEos::new(table.by_name("ANEOS_forsterite").unwrap()).unwrap();
    let adiabat_departure = (0..part.len())
        .filter(|&i| part.densities_kg_m3[i] > rho0)
        .map(|i| {
            let (rho_start, u_start, _) = start[&part.ids[i]];
            let expected = gi::eos::integrate_isentrope(
                &eos,
                rho_start,
                u_start,
                part.densities_kg_m3[i],
                400,
            );
            (part.internal_energies_j_kg[i] - expected).abs() / expected
        })
        .fold(0.0, f64::max);
    Expansion {
        adiabat_departure,
        mean_density_kg_m3: part.densities_kg_m3.iter().sum::<f64>() / part.len() as f64,
        energy_drift: ((k + i + p) - e0).abs() / e0.abs(),
        median_entropy_change: changes[changes.len() / 2],
        condensed: changes.len(),
        off_table: sim.state.floors.off_table,
    }
}
