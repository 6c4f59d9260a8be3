//! ISPH isentrope tables: interpolation error against direct integration, labels that invert
//! the table, the cold curve as the v = 0 isentrope, and states below it refused.

use gi::eos::{integrate_isentrope, Eos, IsentropeTable, MaterialTable, TillotsonEos};

fn granite() -> TillotsonEos {
    TillotsonEos::new(MaterialTable::builtin().by_name("granite").unwrap().clone())
}

/// Below ρ0 on low isentropes (v < u_s) an isentrope meets the tension floor: a kink the
/// table resolves only to first order, bounded on its own below.
fn in_kink_band(rho_over_rho0: f64, v_over_us: f64) -> bool {
    (0.5..1.0).contains(&rho_over_rho0) && v_over_us < 1.0
}

#[test]
fn table_matches_direct_integration() {
    for name in ["granite", "iron"] {
        let eos = TillotsonEos::new(MaterialTable::builtin().by_name(name).unwrap().clone());
        let m = eos.params().clone();
        let v_max = 10.0 * m.us2_j_kg;
        let table = IsentropeTable::new(&eos, v_max);
        let mut worst: f64 = 0.0;
        for a in 0..40 {
            for b in 0..17 {
                // Off-node densities and labels across the table.
                let rho = m.rho0_kg_m3
                    * (1.1e-11f64.ln() + (25.0f64 / 1.1e-11).ln() * (a as f64 + 0.37) / 40.0).exp();
                let v = v_max * ((b as f64 + 0.41) / 17.0).powi(2);
                if in_kink_band(rho / m.rho0_kg_m3, v / m.us_j_kg) {
                    continue;
                }
                let direct = integrate_isentrope(&eos, m.rho0_kg_m3, v, rho, 4000);
                let tab = table.energy(rho, v).unwrap();
                let err = (tab - direct).abs() / direct.abs().max(0.01 * m.us_j_kg);
                worst = worst.max(err);
            }
        }
        println!("{name}: largest relative interpolation error {worst:.2e}");
        assert!(worst < 3e-4, "{name}: interpolation error {worst:e}");
        // Across the kink where an isentrope meets the tension floor below ρ0 the Hermite
        // interpolation in ln ρ is only first order: bound it separately.
        let mut kink: f64 = 0.0;
        for b in 0..147 {
            let v = 0.02 * m.us_j_kg * (1.0 + b as f64 / 3.0);
            for a in 0..80 {
                let rho = m.rho0_kg_m3 * (0.5 + 0.5 * (a as f64 + 0.5) / 80.0);
                let direct = integrate_isentrope(&eos, m.rho0_kg_m3, v, rho, 4000);
                let tab = table.energy(rho, v).unwrap();
                kink = kink.max((tab - direct).abs() / direct.abs().max(0.01 * m.us_j_kg));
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
