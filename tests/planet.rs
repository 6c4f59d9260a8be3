//! Hydrostatic planet models: equilibrium residual, mass closure, convergence with radial
//! resolution, the uniform incompressible sphere, continuity of P across layers, clear
//! errors for impossible requests, and planets of tabulated materials (ANEOS iron and
//! forsterite, whose tables `scripts/fetch-eos-tables.sh` fetches).

#[path = "common/tables.rs"]
mod tables;

use gi::eos::{Eos, Material, MaterialEos, MaterialTable};
use gi::planet::{solve, LayerSpec, Planet, PlanetSpec, Surface, Thermal, EARTH_MASS_KG, G};

fn material(name: &str) -> Material {
    MaterialTable::builtin().by_name(name).unwrap().clone()
}

fn granite_planet(steps: usize) -> PlanetSpec {
    PlanetSpec {
        layers: vec![LayerSpec {
            material: material("granite"),
            mass_fraction: 1.0,
            thermal: Thermal::Isentropic,
        }],
        mass_kg: 0.997 * EARTH_MASS_KG,
        surface: Surface::PressureTemperature {
            pressure_pa: 1e5,
            temperature_k: 2000.0,
        },
        radial_steps: steps,
    }
}

fn two_layer(steps: usize) -> PlanetSpec {
    PlanetSpec {
        layers: vec![
            LayerSpec {
                material: material("iron"),
                mass_fraction: 0.3,
                thermal: Thermal::Isentropic,
            },
            LayerSpec {
                material: material("basalt"),
                mass_fraction: 0.7,
                thermal: Thermal::Isentropic,
            },
        ],
        mass_kg: EARTH_MASS_KG,
        surface: Surface::PressureTemperature {
            pressure_pa: 1e5,
            temperature_k: 2000.0,
        },
        radial_steps: steps,
    }
}

/// max |dP/dr + G m ρ / r²| / |G m ρ / r²| over interior rows, by centred differences.
fn hydrostatic_residual(p: &Planet) -> f64 {
    let pr = &p.profile;
    let mut worst: f64 = 0.0;
    for i in 1..pr.len() - 1 {
        let (r0, r1) = (pr.r_m[i - 1], pr.r_m[i + 1]);
        // Skip the interface (repeated radius) and the first rows near the centre.
        if pr.r_m[i] - r0 <= 0.0
            || r1 - pr.r_m[i] <= 0.0
            || pr.material_id[i - 1] != pr.material_id[i + 1]
            || i < 5
        {
            continue;
        }
        // Second-order three-point derivative on the (locally non-uniform) grid.
        let (h1, h2) = (pr.r_m[i] - r0, r1 - pr.r_m[i]);
        let dp_dr = -h2 / (h1 * (h1 + h2)) * pr.p_pa[i - 1]
            + (h2 - h1) / (h1 * h2) * pr.p_pa[i]
            + h1 / (h2 * (h1 + h2)) * pr.p_pa[i + 1];
        let g = G * pr.m_kg[i] * pr.rho_kg_m3[i] / (pr.r_m[i] * pr.r_m[i]);
        worst = worst.max((dp_dr + g).abs() / g);
    }
    worst
}

/// max over radial steps of |ΔP − ∫ G m ρ / r² dr| / ∫ G m ρ / r² dr, the integral by the
/// trapezoid rule between adjacent rows (interfaces skipped). A table's pressure is linear
/// between its nodes, so P(r) has a kink at every node the profile crosses; a centred
/// difference of P there measures the kink, not the balance of forces, while the integral
/// form measures the balance at second order in the step. The first rows out from the centre
/// are skipped as in [`hydrostatic_residual`]: each holds ~1e14 kg of an Earth, so the mass
/// closure's own tolerance (1e-13 of the total, ~6e11 kg) moves their weight by ~0.1 %.
fn hydrostatic_residual_integral(p: &Planet) -> f64 {
    let pr = &p.profile;
    let g = |i: usize| G * pr.m_kg[i] * pr.rho_kg_m3[i] / (pr.r_m[i] * pr.r_m[i]);
    (5..pr.len() - 1)
        .filter(|&i| pr.r_m[i + 1] > pr.r_m[i] && pr.material_id[i] == pr.material_id[i + 1])
        .map(|i| {
            let weight = 0.5 * (g(i) + g(i + 1)) * (pr.r_m[i + 1] - pr.r_m[i]);
            ((pr.p_pa[i] - pr.p_pa[i + 1]) - weight).abs() / weight
        })
        .fold(0.0, f64::max)
}

/// An iron core under a forsterite mantle, both ANEOS (Stewart et al. 2019, 2020), 1 M⊕,
/// the surface at 1 bar and 2000 K.
fn aneos_earth(thermal: Thermal) -> PlanetSpec {
    tables::fetch_tables();
    let layer = |name: &str, mass_fraction: f64| LayerSpec {
        material: material(name),
        mass_fraction,
        thermal,
    };
    PlanetSpec {
        layers: vec![layer("ANEOS_iron", 0.3), layer("ANEOS_forsterite", 0.7)],
        mass_kg: EARTH_MASS_KG,
        surface: Surface::PressureTemperature {
            pressure_pa: 1e5,
            temperature_k: 2000.0,
        },
        radial_steps: 4000,
    }
}

/// [`aneos_earth`] solved, with the checks every profile passes: no warnings, the mass
/// closed, and the hydrostatic residual (integral form) below 1e-4.
fn hydrostatic_aneos_earth(thermal: Thermal) -> Planet {
    let p = solve(&aneos_earth(thermal)).unwrap();
    assert!(p.warnings.is_empty(), "{thermal}: {:?}", p.warnings);
    assert!(
        p.central_mass_residual.abs() < 1e-10,
        "{thermal}: mass closure {:e}",
        p.central_mass_residual
    );
    let res = hydrostatic_residual_integral(&p);
    println!(
        "ANEOS Earth, {thermal} layers: hydrostatic residual {res:.2e}, R = {:.6e} m, T_c = {:.0} K",
        p.profile.radius_m(),
        p.profile.t_k[0]
    );
    assert!(res < 1e-4, "{thermal}: hydrostatic residual {res:e}");
    p
}

/// The row where the material changes (the interface is listed twice at one radius).
fn interface_row(p: &Planet) -> usize {
    let pr = &p.profile;
    (1..pr.len())
        .find(|&i| pr.material_id[i] != pr.material_id[i - 1])
        .expect("an interface")
}

#[test]
fn a_two_layer_aneos_planet_is_hydrostatic_and_closes_its_mass() {
    let p = hydrostatic_aneos_earth(Thermal::Isentropic);
    let pr = &p.profile;
    let i = interface_row(&p);
    assert!((pr.p_pa[i] / pr.p_pa[i - 1] - 1.0).abs() < 1e-10, "P jumps");
    assert!(
        (pr.t_k[i] - pr.t_k[i - 1]).abs() < 1e-6 * pr.t_k[i],
        "T jumps"
    );
    assert!((pr.m_kg[i] / pr.mass_kg() - 0.3).abs() < 1e-12);
    // The mantle is an adiabat of the table's interpolation: its u rises from the surface by
    // ∫ P/ρ² dρ (eq. 13), here by the trapezoid rule over the profile's rows.
    let mantle = i..pr.len();
    let work: f64 = mantle
        .clone()
        .zip(mantle.clone().skip(1))
        .map(|(j, k)| {
            0.5 * (pr.p_pa[j] / pr.rho_kg_m3[j].powi(2) + pr.p_pa[k] / pr.rho_kg_m3[k].powi(2))
                * (pr.rho_kg_m3[j] - pr.rho_kg_m3[k])
        })
        .sum();
    let du = pr.u_j_kg[i] - pr.u_j_kg[pr.len() - 1];
    println!(
        "mantle: Δu = {du:.6e} J/kg, ∫ P/ρ² dρ = {work:.6e} J/kg, relative difference {:.2e}",
        du / work - 1.0
    );
    assert!(
        (du / work - 1.0).abs() < 3e-8,
        "Δu {du:e} against ∫ P/ρ² dρ {work:e}"
    );
}

#[test]
fn an_entropy_profile_keeps_the_tables_entropy() {
    let p = hydrostatic_aneos_earth(Thermal::Entropy);
    let pr = &p.profile;
    let i = interface_row(&p);
    for (layer, rows) in [("ANEOS_iron", 0..i), ("ANEOS_forsterite", i..pr.len())] {
        let eos = MaterialEos::new(&material(layer)).unwrap();
        let s: Vec<f64> = rows
            .map(|j| eos.entropy(pr.rho_kg_m3[j], pr.u_j_kg[j]).unwrap())
            .collect();
        let top = s[s.len() - 1];
        let drift = s.iter().map(|x| (x / top - 1.0).abs()).fold(0.0, f64::max);
        println!("{layer}: s = {top:.2} J/K/kg, drifts by {drift:.2e}");
        assert!(
            drift < 1e-8,
            "{layer}: s drifts by {drift:e} of its top value"
        );
    }
}

#[test]
fn isothermal_and_power_law_aneos_planets_follow_their_temperature_law() {
    for (thermal, alpha) in [
        (Thermal::Isothermal, 0.0),
        (Thermal::PowerLaw { exponent: 0.5 }, 0.5),
    ] {
        let p = hydrostatic_aneos_earth(thermal);
        let pr = &p.profile;
        let i = interface_row(&p);
        // Each layer's law starts from its own top: the surface, and the core's side of the
        // interface (T is continuous there).
        for (rows, top) in [(0..i, i - 1), (i..pr.len(), pr.len() - 1)] {
            let worst = rows
                .map(|j| {
                    let law = pr.t_k[top] * (pr.rho_kg_m3[j] / pr.rho_kg_m3[top]).powf(alpha);
                    (pr.t_k[j] / law - 1.0).abs()
                })
                .fold(0.0, f64::max);
            println!("  layer topped at row {top}: T departs from the law by {worst:.1e}");
            assert!(
                worst < 1e-14,
                "{thermal}: T departs from ρ^{alpha} by {worst:e}"
            );
        }
    }
}

#[test]
fn an_entropy_profile_needs_an_eos_with_entropy() {
    let mut spec = granite_planet(500);
    spec.layers[0].thermal = Thermal::Entropy;
    let e = solve(&spec).unwrap_err().to_string();
    assert!(
        e.contains("granite") && e.contains("tabulates entropy"),
        "{e}"
    );
}

#[test]
fn granite_planet_is_hydrostatic_and_closes_its_mass() {
    let p = solve(&granite_planet(4000)).unwrap();
    let pr = &p.profile;
    let r = pr.radius_m();
    println!(
        "granite 0.997 M⊕: R = {r:.6e} m, ρ_c = {:.1}, P_c = {:.4e} Pa, T_c = {:.0} K, ρ_s = {:.1}",
        pr.rho_kg_m3[0],
        pr.p_pa[0],
        pr.t_k[0],
        pr.rho_kg_m3[pr.len() - 1]
    );
    // Mass closure: M(R) is the requested mass, the enclosed mass vanishes at the centre.
    assert_eq!(pr.mass_kg(), 0.997 * EARTH_MASS_KG);
    assert!(
        p.central_mass_residual.abs() < 1e-10,
        "residual {:e}",
        p.central_mass_residual
    );
    // ∫ 4π r² ρ dr (trapezoid) agrees with M to the quadrature's accuracy.
    let mut m = 0.0;
    for i in 1..pr.len() {
        let f = |j: usize| 4.0 * std::f64::consts::PI * pr.r_m[j].powi(2) * pr.rho_kg_m3[j];
        m += 0.5 * (f(i) + f(i - 1)) * (pr.r_m[i] - pr.r_m[i - 1]);
    }
    assert!(
        (m / pr.mass_kg() - 1.0).abs() < 1e-6,
        "∫ρ dV / M − 1 = {:e}",
        m / pr.mass_kg() - 1.0
    );
    let res = hydrostatic_residual(&p);
    assert!(res < 1e-4, "hydrostatic residual {res:e}");
    // Pressure and density rise monotonically inwards; the surface has the asked state.
    assert!(pr.p_pa.windows(2).all(|w| w[0] >= w[1]));
    assert!(pr.rho_kg_m3.windows(2).all(|w| w[0] >= w[1]));
    assert!((pr.p_pa[pr.len() - 1] - 1e5).abs() < 1.0);
    assert!((pr.t_k[pr.len() - 1] - 2000.0).abs() < 1e-6);
    // An Earth-mass rock planet is roughly Earth-sized.
    assert!(r > 0.8 * 6.371e6 && r < 1.3 * 6.371e6, "R = {r:e}");
}

#[test]
fn profile_converges_with_radial_resolution() {
    let reference = solve(&two_layer(8000)).unwrap().profile;
    let mut last = f64::INFINITY;
    for steps in [250, 500, 1000, 2000] {
        let p = solve(&two_layer(steps)).unwrap().profile;
        let err = (p.radius_m() / reference.radius_m() - 1.0)
            .abs()
            .max((p.p_pa[0] / reference.p_pa[0] - 1.0).abs());
        println!("{steps} steps: |ΔR/R|, |ΔP_c/P_c| up to {err:.3e}");
        // The steps are halved where RK4 and two half steps disagree (at the EOS's kinks,
        // u = u_s and ρ = ρ0), so every resolution reaches the same profile to about the
        // step control's tolerance, and it is the halving, not the base step, that converges.
        assert!(err < 2e-9, "{steps} steps: error {err:e}");
        last = err;
    }
    assert!(last < 5e-10, "2000 steps still differ by {last:e}");
}

#[test]
fn incompressible_sphere_matches_the_analytic_pressure() {
    // A Tillotson material so stiff that ρ stays at ρ0 to 1e-6, with no thermal pressure:
    // P(r) = (2π/3) G ρ0² (R² − r²), R = (3M / 4πρ0)^(1/3).
    let mut stiff = MaterialTable::builtin()
        .tillotson("granite", "test")
        .unwrap()
        .clone();
    stiff.name = "stiff".into();
    stiff.a = 0.0;
    stiff.b = 0.0;
    stiff.a_pa = 1e18;
    stiff.b_pa = 0.0;
    let mass = 0.1 * EARTH_MASS_KG;
    let spec = PlanetSpec {
        layers: vec![LayerSpec {
            material: stiff.clone().into(),
            mass_fraction: 1.0,
            thermal: Thermal::Isentropic,
        }],
        mass_kg: mass,
        surface: Surface::DensityEnergy {
            density_kg_m3: stiff.rho0_kg_m3,
            energy_j_kg: 0.0,
        },
        radial_steps: 2000,
    };
    let p = solve(&spec).unwrap();
    let rho0 = stiff.rho0_kg_m3;
    let r_analytic = (3.0 * mass / (4.0 * std::f64::consts::PI * rho0)).cbrt();
    assert!((p.profile.radius_m() / r_analytic - 1.0).abs() < 1e-6);
    let p_c = 2.0 * std::f64::consts::PI / 3.0 * G * rho0 * rho0 * r_analytic * r_analytic;
    for (r, pr) in p.profile.r_m.iter().zip(&p.profile.p_pa) {
        let expected =
            2.0 * std::f64::consts::PI / 3.0 * G * rho0 * rho0 * (r_analytic.powi(2) - r * r);
        assert!(
            (pr - expected).abs() < 1e-5 * p_c,
            "r = {r:e}: P = {pr:e}, analytic {expected:e}"
        );
    }
}

#[test]
fn pressure_and_temperature_are_continuous_across_the_core_mantle_interface() {
    let p = solve(&two_layer(4000)).unwrap();
    let pr = &p.profile;
    let i = (1..pr.len())
        .find(|&i| pr.material_id[i] != pr.material_id[i - 1])
        .expect("an interface");
    assert_eq!(
        pr.r_m[i],
        pr.r_m[i - 1],
        "the interface row is repeated at one radius"
    );
    assert!((pr.p_pa[i] / pr.p_pa[i - 1] - 1.0).abs() < 1e-10, "P jumps");
    assert!(
        (pr.t_k[i] - pr.t_k[i - 1]).abs() < 1e-6 * pr.t_k[i],
        "T jumps"
    );
    assert!(
        pr.rho_kg_m3[i - 1] > 1.5 * pr.rho_kg_m3[i],
        "iron core denser than the mantle"
    );
    // The core holds 30 % of the mass.
    assert!((pr.m_kg[i] / pr.mass_kg() - 0.3).abs() < 1e-12);
    assert!(hydrostatic_residual(&p) < 1e-4);
}

#[test]
fn isothermal_power_law_and_uniform_energy_layers_keep_their_profile() {
    for thermal in [
        Thermal::Isothermal,
        Thermal::UniformEnergy,
        Thermal::PowerLaw { exponent: 0.5 },
    ] {
        let mut spec = granite_planet(2000);
        spec.layers[0].thermal = thermal;
        let p = solve(&spec).unwrap();
        let pr = &p.profile;
        let top = pr.len() - 1;
        for i in 0..pr.len() {
            match thermal {
                Thermal::Isothermal => assert!((pr.t_k[i] - pr.t_k[top]).abs() < 1e-6),
                Thermal::PowerLaw { exponent } => {
                    let law = pr.t_k[top] * (pr.rho_kg_m3[i] / pr.rho_kg_m3[top]).powf(exponent);
                    assert!(
                        (pr.t_k[i] / law - 1.0).abs() < 1e-14,
                        "row {i}: T = {} K, the law gives {law} K",
                        pr.t_k[i]
                    );
                }
                _ => assert_eq!(pr.u_j_kg[i], pr.u_j_kg[top]),
            }
        }
        assert!(hydrostatic_residual(&p) < 1e-4, "{thermal:?}");
    }
}

#[test]
fn a_power_law_of_exponent_zero_is_the_isotherm() {
    let solve_with = |thermal| {
        let mut spec = two_layer(2000);
        for l in &mut spec.layers {
            l.thermal = thermal;
        }
        solve(&spec).unwrap()
    };
    let iso = solve_with(Thermal::Isothermal);
    let flat = solve_with(Thermal::PowerLaw { exponent: 0.0 });
    let (r_iso, r_flat) = (iso.profile.radius_m(), flat.profile.radius_m());
    println!("isothermal R = {r_iso:.9e} m, power=0 R = {r_flat:.9e} m");
    assert!((r_flat / r_iso - 1.0).abs() < 1e-12);
}

#[test]
fn thermal_profiles_read_as_they_are_written() {
    for t in [
        Thermal::Isentropic,
        Thermal::Isothermal,
        Thermal::UniformEnergy,
        Thermal::Entropy,
        Thermal::PowerLaw { exponent: -0.25 },
    ] {
        assert_eq!(t.name().parse::<Thermal>(), Ok(t));
    }
    assert_eq!("uniform-energy".parse(), Ok(Thermal::UniformEnergy));
    for (bad, says) in [
        ("power=", "exponent"),
        ("power=inf", "exponent"),
        ("hot", "power=ALPHA"),
    ] {
        let e = bad.parse::<Thermal>().unwrap_err();
        assert!(e.contains(bad) && e.contains(says), "{bad}: {e}");
    }
}

#[test]
fn paper_surface_on_a_warm_isentrope_is_flagged() {
    let mut spec = granite_planet(1000);
    spec.surface = Surface::DensityEnergy {
        density_kg_m3: 2700.0,
        energy_j_kg: 790.0 * 2000.0,
    };
    let p = solve(&spec).unwrap();
    // The paper's boundary on a warm isentrope: granite at ρ0 and u = c_v·2000 K has
    // P ≈ 7.2 GPa.
    assert!(
        (p.surface_pressure_pa / 7.2e9 - 1.0).abs() < 0.01,
        "P_s = {:e}",
        p.surface_pressure_pa
    );
    assert!(
        p.warnings.iter().any(|w| w.contains("far from zero")),
        "{:?}",
        p.warnings
    );
    // On the cold curve the same surface is at zero pressure and no warning is given.
    spec.surface = Surface::DensityEnergy {
        density_kg_m3: 2700.0,
        energy_j_kg: 0.0,
    };
    let p = solve(&spec).unwrap();
    assert_eq!(p.surface_pressure_pa, 0.0);
    assert!(p.warnings.is_empty());
}

#[test]
fn impossible_requests_are_clear_errors() {
    let mut spec = two_layer(500);
    spec.layers[0].mass_fraction = 0.5;
    let e = solve(&spec).unwrap_err().to_string();
    assert!(e.contains("sum to 1.2"), "{e}");

    let mut spec = granite_planet(500);
    spec.surface = Surface::PressureTemperature {
        pressure_pa: 1e16,
        temperature_k: 2000.0,
    };
    let e = solve(&spec).unwrap_err().to_string();
    assert!(e.contains("surface state unreachable"), "{e}");

    let mut spec = granite_planet(500);
    spec.mass_kg = -1.0;
    assert!(solve(&spec)
        .unwrap_err()
        .to_string()
        .contains("mass must be > 0"));
}
