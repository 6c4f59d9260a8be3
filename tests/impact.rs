//! The two-body impact set-up against the Kepler orbit: two point masses placed by
//! `TwoBody::place` and integrated with gi's own leapfrog reach contact at the time, speed and
//! impact parameter asked, on bound and unbound orbits; impossible starts are refused.

use gi::engine::Simulation;
use gi::eos::MaterialTable;
use gi::physics::{Gravity, Physics};
use gi::planet::G;
use gi::scene::impact::{ImpactError, Start, TwoBody};
use gi_analysis::snapshot::Particles;

const M_EARTH: f64 = 5.972e24;

fn orbit(v_over_escape: f64, b: f64) -> TwoBody {
    let mut o = TwoBody {
        target_mass_kg: 0.997 * M_EARTH,
        impactor_mass_kg: 0.099 * M_EARTH,
        target_radius_m: 6.4e6,
        impactor_radius_m: 3.1e6,
        impact_parameter: b,
        contact_speed_m_s: 1.0,
    };
    o.contact_speed_m_s = v_over_escape * o.escape_speed_m_s();
    o
}

fn point_masses(o: &TwoBody, start: Start) -> (Particles, f64) {
    let p = o.place(start).unwrap();
    let particles = Particles {
        positions_m: vec![p.target_position_m, p.impactor_position_m],
        velocities_m_s: vec![p.target_velocity_m_s, p.impactor_velocity_m_s],
        masses_kg: vec![o.target_mass_kg, o.impactor_mass_kg],
        internal_energies_j_kg: vec![0.0; 2],
        densities_kg_m3: vec![2700.0; 2],
        pressures_pa: vec![0.0; 2],
        smoothing_lengths_m: vec![1.0; 2],
        ids: vec![0, 1],
        material_ids: vec![151; 2],
        temperatures_k: None,
        potentials_j_kg: None,
        isentrope_labels_j_kg: None,
    };
    (particles, p.time_to_contact_s)
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Integrates the placed point masses for the predicted time to contact and checks the state
/// there against the requested contact.
fn reaches_contact(o: &TwoBody, start: Start) {
    let (particles, t_contact) = point_masses(o, start);
    let physics = Physics {
        gravity: Gravity::Direct,
        softening_m: Some(1.0),
        hydro: false,
        viscosity: false,
        ..Physics::default()
    };
    let mut sim = Simulation::new(particles, &MaterialTable::builtin(), physics).unwrap();
    let steps = 20_000;
    let dt = t_contact / steps as f64;
    for _ in 0..steps {
        sim.step(dt).unwrap();
    }
    let p = &sim.state.particles;
    // Particles are reordered by the tree; find them by ID.
    let at = |id: u64| p.ids.iter().position(|&i| i == id).unwrap();
    let (t, i) = (at(0), at(1));
    let r = sub(p.positions_m[i], p.positions_m[t]);
    let v = sub(p.velocities_m_s[i], p.velocities_m_s[t]);
    let sep = norm(r);
    let speed = norm(v);
    let rc = o.contact_separation_m();
    assert!(
        ((sep - rc) / rc).abs() < 1e-4,
        "separation at predicted contact {sep:e} m vs R_t + R_i = {rc:e} m"
    );
    assert!(
        ((speed - o.contact_speed_m_s) / o.contact_speed_m_s).abs() < 1e-4,
        "speed at contact {speed} m/s vs v_imp {}",
        o.contact_speed_m_s
    );
    let cross_z = r[0] * v[1] - r[1] * v[0];
    let b = cross_z / (sep * speed);
    assert!(
        (b - o.impact_parameter).abs() < 1e-3,
        "impact parameter at contact {b} vs {}",
        o.impact_parameter
    );
    // Centre-of-mass frame: total momentum zero, centre of mass at the origin.
    let m = o.target_mass_kg + o.impactor_mass_kg;
    for k in 0..3 {
        let com = (p.masses_kg[t] * p.positions_m[t][k] + p.masses_kg[i] * p.positions_m[i][k]) / m;
        assert!(
            com.abs() < 1e-6 * rc,
            "centre of mass off the origin: {com} m"
        );
    }
}

#[test]
fn unbound_orbit_reaches_contact_as_asked() {
    let o = orbit(1.5, 0.71);
    reaches_contact(&o, Start::TimeBeforeContact(1800.0));
}

#[test]
fn bound_orbit_reaches_contact_as_asked() {
    let o = orbit(0.8, 0.5);
    reaches_contact(&o, Start::Separation(2.0 * o.contact_separation_m()));
}

#[test]
fn grazing_and_head_on_orbits_reach_contact() {
    reaches_contact(&orbit(1.05, 1.0), Start::TimeBeforeContact(1200.0));
    reaches_contact(&orbit(1.05, 0.0), Start::TimeBeforeContact(1200.0));
}

#[test]
fn placement_has_the_orbit_energy_and_angular_momentum() {
    let o = orbit(1.1, 0.71);
    let p = o.place(Start::TimeBeforeContact(3600.0)).unwrap();
    let r = sub(p.impactor_position_m, p.target_position_m);
    let v = sub(p.impactor_velocity_m_s, p.target_velocity_m_s);
    let mu = G * (o.target_mass_kg + o.impactor_mass_kg);
    let eps = 0.5 * norm(v).powi(2) - mu / norm(r);
    let h = r[0] * v[1] - r[1] * v[0];
    let (eps0, h0) = (
        0.5 * o.contact_speed_m_s.powi(2) - mu / o.contact_separation_m(),
        o.contact_separation_m() * o.contact_speed_m_s * o.impact_parameter,
    );
    assert!(((eps - eps0) / eps0).abs() < 1e-12, "ε {eps} vs {eps0}");
    assert!(((h - h0) / h0).abs() < 1e-12, "h {h} vs {h0}");
    assert!((p.time_to_contact_s - 3600.0).abs() < 1e-6);
    // Approaching: the relative radial velocity is negative.
    assert!(r[0] * v[0] + r[1] * v[1] < 0.0);
}

#[test]
fn impossible_starts_are_refused() {
    let bound = orbit(0.5, 0.3);
    let rc = bound.contact_separation_m();
    assert!(matches!(
        bound.place(Start::Separation(0.5 * rc)),
        Err(ImpactError::InsideContact { .. })
    ));
    assert!(matches!(
        bound.place(Start::Separation(100.0 * rc)),
        Err(ImpactError::BeyondApoapsis { .. })
    ));
    assert!(matches!(
        bound.place(Start::TimeBeforeContact(1e9)),
        Err(ImpactError::TimeBeyondApoapsis { .. })
    ));
    let mut bad = bound;
    bad.impact_parameter = 1.2;
    assert!(matches!(
        bad.place(Start::Separation(2.0 * rc)),
        Err(ImpactError::ImpactParameter(_))
    ));
}

#[test]
fn near_parabolic_orbit_agrees_with_its_neighbours() {
    // Kepler's equation on either side, the integral at ε ≈ 0: the time is continuous.
    let times: Vec<f64> = [1.0 - 1e-4, 1.0, 1.0 + 1e-4]
        .iter()
        .map(|&f| orbit(f, 0.71).time_to_contact_s(2.0 * orbit(f, 0.71).contact_separation_m()))
        .collect();
    assert!(((times[1] - times[0]) / times[1]).abs() < 1e-3, "{times:?}");
    assert!(((times[2] - times[1]) / times[1]).abs() < 1e-3, "{times:?}");
    reaches_contact(&orbit(1.0, 0.71), Start::TimeBeforeContact(1500.0));
}
