//! ISPH isentrope tables: interpolation error against direct integration, labels that invert
//! the table, the cold curve as the v = 0 isentrope, and states below it refused.

use gi::eos::{integrate_isentrope, Eos, IsentropeTable, MaterialTable, TillotsonEos};

fn granite() -> TillotsonEos {
    TillotsonEos::new(
        MaterialTable::builtin()
            .tillotson("granite", "test")
            .unwrap()
            .clone(),
    )
}

/// Below ρ0 on low isentropes (v < u_s) an isentrope meets the tension floor: a kink the
/// table resolves only to first order, bounded on its own below.
fn in_kink_band(rho_over_rho0: f64, v_over_us: f64) -> bool {
    (0.5..1.0).contains(&rho_over_rho0) && v_over_us < 1.0
}

/// Far below ρ0 the hot isentropes descend to u_s' and stay there: just below u_s' the
/// partial-vaporisation pressure (region III) is dominated by the cold term's tension and is
/// floored to zero, so u freezes. At fixed ρ, u(ρ, v) is then flat at u_s' up to some label
/// and rises beyond it, a kink in the label direction bounded on its own below.
fn at_vaporisation_kink(u: f64, us2: f64) -> bool {
    (u / us2 - 1.0).abs() < 0.2
}

#[test]
fn table_matches_direct_integration() {
    for name in ["granite", "iron"] {
        let eos = TillotsonEos::new(
            MaterialTable::builtin()
                .tillotson(name, "test")
                .unwrap()
                .clone(),
        );
        let m = eos.params().clone();
        // The table a run builds.
        let v_max = gi::engine::ISPH_LABEL_MAX_FACTOR * m.us2_j_kg;
        let table = IsentropeTable::new(&eos, v_max);
        let err_at = |rho: f64, v: f64| {
            // Accurate enough to measure the table: the reference's own error is below 1e-5.
            let direct = integrate_isentrope(&eos, m.rho0_kg_m3, v, rho, 12000);
            let tab = table.energy(rho, v).unwrap();
            (
                (tab - direct).abs() / direct.abs().max(0.01 * m.us_j_kg),
                direct,
            )
        };
        let (mut smooth, mut vaporisation): (f64, f64) = (0.0, 0.0);
        for a in 0..40 {
            for b in 0..60 {
                // Off-node densities across the table, labels log-spaced from 1e-3 u_s to v_max.
                let rho = m.rho0_kg_m3
                    * (1.1e-11f64.ln() + (25.0f64 / 1.1e-11).ln() * (a as f64 + 0.37) / 40.0).exp();
                let v =
                    1e-3 * m.us_j_kg * (v_max / (1e-3 * m.us_j_kg)).powf((b as f64 + 0.41) / 60.0);
                if in_kink_band(rho / m.rho0_kg_m3, v / m.us_j_kg) {
                    continue;
                }
                let (err, direct) = err_at(rho, v);
                if at_vaporisation_kink(direct, m.us2_j_kg) {
                    vaporisation = vaporisation.max(err);
                } else {
                    smooth = smooth.max(err);
                }
            }
        }
        println!(
            "{name}: largest relative interpolation error {smooth:.2e}, at u_s' {vaporisation:.2e}"
        );
        assert!(smooth < 3e-4, "{name}: interpolation error {smooth:e}");
        assert!(
            vaporisation < 1e-2,
            "{name}: interpolation error at u_s' {vaporisation:e}"
        );
        // Across the kink where an isentrope meets the tension floor below ρ0 the Hermite
        // interpolation in ln ρ is only first order: bound it separately.
        let mut kink: f64 = 0.0;
        for b in 0..147 {
            let v = 0.02 * m.us_j_kg * (1.0 + b as f64 / 3.0);
            for a in 0..80 {
                let rho = m.rho0_kg_m3 * (0.5 + 0.5 * (a as f64 + 0.5) / 80.0);
                kink = kink.max(err_at(rho, v).0);
            }
        }
        println!("{name}: largest relative error across the tension kink {kink:.2e}");
        assert!(
            kink < 5e-3,
            "{name}: interpolation error at the kink {kink:e}"
        );
    }
}

#[test]
fn labels_invert_the_table_and_v0_is_the_cold_curve() {
    let eos = granite();
    let m = eos.params().clone();
    let table = IsentropeTable::new(&eos, 10.0 * m.us2_j_kg);
    for rho in [300.0, 1500.0, 2700.0, 5000.0, 20000.0] {
        let cold = table.energy(rho, 0.0).unwrap();
        assert!(
            (cold - eos.cold_energy(rho)).abs() < 1e-3 * m.us_j_kg,
            "ρ = {rho}"
        );
        for v in [1e5, 3e6, 4e7] {
            let u = table.energy(rho, v).unwrap();
            let back = table.label(rho, u).unwrap();
            assert!(
                (back - v).abs() < 1e-8 * v,
                "ρ = {rho}, v = {v}: label {back}"
            );
        }
        // Below the cold curve there is no isentrope.
        if cold > 1.0 {
            assert!(table.label(rho, 0.5 * cold).is_none());
        }
    }
    assert!(
        table.energy(1e9, 1e6).is_none(),
        "outside the table is refused, not extrapolated"
    );
}

/// Hot vapour far below ρ0 (ejecta of an impact expanding into vacuum) lies on isentropes
/// whose u at ρ0 is many decades above u_s': the run's table must still label it, and the
/// label must carry the state back to itself. Sim1 stopped on (5e-3 ρ0, 2.5e7 J/kg) when the
/// labels ended at 20 u_s'.
#[test]
fn hot_expanded_states_have_labels() {
    for name in ["granite", "iron"] {
        let eos = TillotsonEos::new(
            MaterialTable::builtin()
                .tillotson(name, "test")
                .unwrap()
                .clone(),
        );
        let m = eos.params().clone();
        let table = IsentropeTable::new(&eos, gi::engine::ISPH_LABEL_MAX_FACTOR * m.us2_j_kg);
        for (rho_over_rho0, u) in [(5e-3, 2.5e7), (1e-6, 1e8), (1.1e-11, 20.0 * m.us2_j_kg)] {
            let rho = rho_over_rho0 * m.rho0_kg_m3;
            let v = table
                .label(rho, u)
                .unwrap_or_else(|| panic!("{name}: no label for ρ = {rho}, u = {u}"));
            // The label is u at ρ0 on the isentrope through the state.
            let direct = integrate_isentrope(&eos, rho, u, m.rho0_kg_m3, 20000);
            println!(
                "{name}: ρ/ρ0 = {rho_over_rho0:e}, u = {u:e}: v = {v:.4e} (direct {direct:.4e})"
            );
            assert!(
                (v - direct).abs() < 1e-3 * direct,
                "{name}: label {v} vs {direct}"
            );
            let back = table.energy(rho, v).unwrap();
            assert!((back - u).abs() < 1e-8 * u, "{name}: {back} vs {u}");
        }
    }
}

/// Relabelling after viscous heating starts from the particle's old label: it must find the
/// label Brent finds over the whole table, for small and large heating, near the cold curve,
/// across the tension-floor kink and for hot expanded states, and refuse what `label` refuses.
#[test]
fn relabel_from_a_nearby_label_agrees_with_the_full_search() {
    let eos = granite();
    let m = eos.params().clone();
    let table = IsentropeTable::new(&eos, gi::engine::ISPH_LABEL_MAX_FACTOR * m.us2_j_kg);
    let mut worst: f64 = 0.0;
    for rho_over_rho0 in [1e-8, 1e-3, 0.3, 0.8, 0.99, 1.0, 1.5, 5.0] {
        let rho = rho_over_rho0 * m.rho0_kg_m3;
        for v in [1e2, 1e5, 3e6, 4e7, 1e10] {
            let u = table.energy(rho, v).unwrap();
            for heating in [1e-9, 1e-4, 0.1, 3.0] {
                let hotter = u * (1.0 + heating);
                let (full, near) = (table.label(rho, hotter), table.relabel(rho, hotter, v));
                let (full, near) = (full.unwrap(), near.unwrap());
                worst = worst.max((near - full).abs() / full);
                assert!(
                    (near - full).abs() <= 2e-11 * full,
                    "ρ/ρ0 = {rho_over_rho0}, v = {v}, heating {heating}: {near} vs {full}"
                );
            }
        }
        let cold = table.energy(rho, 0.0).unwrap();
        if cold > 1.0 {
            assert!(
                table.relabel(rho, 0.5 * cold, 1e3).is_none(),
                "below the cold curve"
            );
        }
    }
    println!("largest relative difference of relabel against label: {worst:.2e}");
}
