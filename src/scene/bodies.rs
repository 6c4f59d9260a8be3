//! From a scene's `[[body]]` entries to one set of particles: each planet solved and
//! realised (or read from its file), centred on its own centre of mass, numbered by body
//! (IDs of body k start at k·BODY_ID_STRIDE), and put in place by the `[impact]` orbit or its
//! own position and velocity.

use super::impact::{Placement, TwoBody};
use super::{BodySpec, LatticeShape, LatticeSpec, LoadedScene};
use crate::eos::MaterialTable;
use crate::ic::{realise, IcOptions, Refinement, RelaxFor, SettleFor};
use crate::planet::{solve, LayerSpec, PlanetSpec, Surface, EARTH_MASS_KG};
use anyhow::Context;
use gi_analysis::profile::RadialProfile;
use gi_analysis::snapshot::schema::BODY_ID_STRIDE;
use gi_analysis::snapshot::{Particles, Snapshot};

/// Radial steps of the hydrostatic solver for scene bodies.
const RADIAL_STEPS: usize = 4000;

/// One body before placement, centred on its centre of mass at rest.
#[derive(Debug, Clone)]
pub struct Body {
    pub name: String,
    pub particles: Particles,
    /// Total mass (kg).
    pub mass_kg: f64,
    /// Outer radius (m): the profile's, or the farthest particle's for a file body.
    pub radius_m: f64,
    pub profile: Option<RadialProfile>,
}

/// The scene's particles at t = 0.
#[derive(Debug, Clone)]
pub struct InitialState {
    pub particles: Particles,
    /// Built-in materials, the scene's own, and those of body files.
    pub table: MaterialTable,
    pub bodies: Vec<Body>,
    pub placement: Option<Placement>,
    pub warnings: Vec<String>,
}

/// Builds every body of `loaded` and places them.
pub fn build(loaded: &LoadedScene) -> anyhow::Result<InitialState> {
    let scene = &loaded.scene;
    let mut table = MaterialTable::builtin();
    if let Some(f) = &scene.materials_file {
        let path = loaded.resolve_path(f);
        table
            .load_toml_file(&path)
            .with_context(|| format!("{}: materials_file", loaded.source))?;
    }
    let mut warnings = Vec::new();
    let mut bodies = Vec::new();
    for (k, spec) in scene.bodies.iter().enumerate() {
        let mut body = match (&spec.file, &spec.lattice) {
            (Some(f), _) => body_from_file(loaded, spec, &loaded.resolve_path(f), &mut table)?,
            (None, Some(l)) => body_from_lattice(loaded, spec, l, &table)?,
            (None, None) => body_from_planet(loaded, spec, &table, &mut warnings)?,
        };
        renumber(&mut body.particles, k as u64);
        bodies.push(body);
    }
    let placement = match &scene.impact {
        Some(imp) => {
            let index = |name: &str| {
                bodies
                    .iter()
                    .position(|b| b.name == name)
                    .expect("checked when the scene was read")
            };
            let (t, i) = (index(&imp.target), index(&imp.impactor));
            let orbit = TwoBody {
                target_mass_kg: bodies[t].mass_kg,
                impactor_mass_kg: bodies[i].mass_kg,
                target_radius_m: bodies[t].radius_m,
                impactor_radius_m: bodies[i].radius_m,
                impact_parameter: imp.impact_parameter,
                contact_speed_m_s: imp.contact_speed_m_s,
            };
            let p = orbit
                .place(LoadedScene::impact_start(imp))
                .with_context(|| format!("{}: [impact]", loaded.source))?;
            shift(
                &mut bodies[t].particles,
                p.target_position_m,
                p.target_velocity_m_s,
            );
            shift(
                &mut bodies[i].particles,
                p.impactor_position_m,
                p.impactor_velocity_m_s,
            );
            Some(p)
        }
        None => {
            for (b, spec) in bodies.iter_mut().zip(&scene.bodies) {
                shift(&mut b.particles, spec.position_m, spec.velocity_m_s);
            }
            None
        }
    };
    // A scene has at least one body (checked when it was read).
    let mut particles = bodies[0].particles.clone();
    for b in &bodies[1..] {
        particles.append(b.particles.clone());
    }
    Ok(InitialState {
        particles,
        table,
        bodies,
        placement,
        warnings,
    })
}

fn body_from_planet(
    loaded: &LoadedScene,
    spec: &BodySpec,
    table: &MaterialTable,
    warnings: &mut Vec<String>,
) -> anyhow::Result<Body> {
    let ctx = || format!("{}: body '{}'", loaded.source, spec.name);
    let layers = spec
        .layers
        .iter()
        .map(|l| {
            Ok(LayerSpec {
                material: table.by_name(&l.material)?.clone(),
                mass_fraction: l.mass_fraction,
                thermal: l.thermal,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()
        .with_context(ctx)?;
    let planet = solve(&PlanetSpec {
        layers,
        mass_kg: spec.mass_earth.expect("checked when the scene was read") * EARTH_MASS_KG,
        surface: Surface::PressureTemperature {
            pressure_pa: spec.surface_pressure_pa,
            temperature_k: spec.surface_temperature_k,
        },
        radial_steps: RADIAL_STEPS,
    })
    .with_context(ctx)?;
    warnings.extend(
        planet
            .warnings
            .iter()
            .map(|w| format!("body '{}': {w}", spec.name)),
    );
    let opts = IcOptions {
        seed: spec.seed,
        centre: spec.centre.unwrap_or_default(),
        ..IcOptions::new(
            spec.method,
            spec.particles.expect("checked when the scene was read"),
        )
    };
    let refine = Refinement {
        // Balanced under the forces the run will use.
        balance_forces: spec.balance_forces.then_some(loaded.scene.physics),
        match_density: spec.match_density,
        settle: spec.settle_iterations.map(|iterations| SettleFor {
            physics: loaded.scene.physics,
            iterations,
        }),
        relax: spec.relax_s.map(|duration_s| RelaxFor {
            physics: loaded.scene.physics,
            duration_s,
        }),
    };
    let realised = realise(&planet.profile, &opts, refine, table, |_| ()).with_context(ctx)?;
    if let Some(r) = realised.relaxed.as_ref().filter(|r| r.outside_layer > 0) {
        warnings.push(format!(
            "body '{}': relaxation left {} particles outside their layer's radial range (beyond the surface or across an interface), given its nearest state",
            spec.name, r.outside_layer
        ));
    }
    let particles = realised.particles;
    let mut body = Body {
        name: spec.name.clone(),
        mass_kg: particles.masses_kg.iter().sum(),
        radius_m: planet.profile.radius_m(),
        profile: Some(planet.profile),
        particles,
    };
    centre(&mut body.particles);
    Ok(body)
}

fn body_from_file(
    loaded: &LoadedScene,
    spec: &BodySpec,
    path: &std::path::Path,
    table: &mut MaterialTable,
) -> anyhow::Result<Body> {
    let context = || format!("{}: body '{}'", loaded.source, spec.name);
    let snap = Snapshot::read(path).with_context(context)?;
    let remap = spec
        .id_remap()
        .map_err(anyhow::Error::msg)
        .with_context(context)?;
    for m in snap.materials.materials() {
        if remap.iter().any(|&(id, _)| id == m.id()) {
            continue;
        }
        match table.by_id(m.id()) {
            Ok(known) if known == m => {}
            Ok(_) => anyhow::bail!(
                "{}: material {} (ID {}) differs from gi's material of that ID",
                path.display(),
                m.name(),
                m.id()
            ),
            Err(_) => table.add(m.clone())?,
        }
    }
    let mut particles = snap.particles;
    for &(from, name) in &remap {
        let to = table.by_name(name).with_context(context)?.id();
        let mut found = false;
        for id in particles.material_ids.iter_mut().filter(|id| **id == from) {
            *id = to;
            found = true;
        }
        if !found {
            anyhow::bail!(
                "{}: read_ids_as: no particle of {} has material ID {from}",
                context(),
                path.display()
            );
        }
    }
    centre(&mut particles);
    let radius_m = particles
        .positions_m
        .iter()
        .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
        .fold(0.0, f64::max);
    Ok(Body {
        name: spec.name.clone(),
        mass_kg: particles.masses_kg.iter().sum(),
        radius_m: snap.profile.as_ref().map_or(radius_m, |p| p.radius_m()),
        profile: snap.profile,
        particles,
    })
}

/// Kernel support of lattice particles before the first smoothing-length solve (spacings).
const LATTICE_SUPPORT_SPACINGS: f64 = 2.5;

fn body_from_lattice(
    loaded: &LoadedScene,
    spec: &BodySpec,
    l: &LatticeSpec,
    table: &MaterialTable,
) -> anyhow::Result<Body> {
    let name = spec
        .material
        .as_deref()
        .expect("checked when the scene was read");
    let material = table
        .by_name(name)
        .with_context(|| format!("{}: body '{}'", loaded.source, spec.name))?;
    let d = l.spacing_m;
    // Cell centres of a lattice symmetric about the origin, inside the shape.
    let half: [f64; 3] = match (l.shape, l.radius_m, l.size_m) {
        (LatticeShape::Sphere, Some(r), _) => [r; 3],
        (LatticeShape::Box, _, Some(s)) => [0.5 * s[0], 0.5 * s[1], 0.5 * s[2]],
        _ => unreachable!("checked when the scene was read"),
    };
    let inside = |x: [f64; 3]| match l.shape {
        LatticeShape::Sphere => (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt() < half[0],
        LatticeShape::Box => (0..3).all(|k| x[k].abs() < half[k]),
    };
    let cells = half.map(|h| (h / d).ceil() as i64);
    let mut p = Particles::default();
    for i in -cells[0]..cells[0] {
        for j in -cells[1]..cells[1] {
            for k in -cells[2]..cells[2] {
                let x = [
                    (i as f64 + 0.5) * d,
                    (j as f64 + 0.5) * d,
                    (k as f64 + 0.5) * d,
                ];
                if inside(x) {
                    p.positions_m.push(x);
                }
            }
        }
    }
    let n = p.positions_m.len();
    p.velocities_m_s = vec![[0.0; 3]; n];
    p.masses_kg = vec![l.density_kg_m3 * d * d * d; n];
    p.internal_energies_j_kg = vec![l.energy_j_kg; n];
    p.densities_kg_m3 = vec![l.density_kg_m3; n];
    p.pressures_pa = vec![0.0; n];
    p.smoothing_lengths_m = vec![LATTICE_SUPPORT_SPACINGS * d; n];
    p.ids = (0..n as u64).collect();
    p.material_ids = vec![material.id(); n];
    Ok(Body {
        name: spec.name.clone(),
        mass_kg: p.masses_kg.iter().sum(),
        radius_m: half.iter().copied().fold(0.0, f64::max),
        profile: None,
        particles: p,
    })
}

/// Moves the particles to their centre-of-mass frame (position and velocity).
fn centre(p: &mut Particles) {
    let all: Vec<usize> = (0..p.len()).collect();
    let (_, x, v) = gi_analysis::bound::centre_of_mass(p, &all);
    shift(p, x.map(|c| -c), v.map(|c| -c));
}

fn shift(p: &mut Particles, dx: [f64; 3], dv: [f64; 3]) {
    for (x, v) in p.positions_m.iter_mut().zip(&mut p.velocities_m_s) {
        for k in 0..3 {
            x[k] += dx[k];
            v[k] += dv[k];
        }
    }
}

/// IDs k·BODY_ID_STRIDE + 0, 1, ... for body k (the IDs of a file body are replaced).
fn renumber(p: &mut Particles, body: u64) {
    for (i, id) in p.ids.iter_mut().enumerate() {
        *id = body * BODY_ID_STRIDE + i as u64;
    }
}
