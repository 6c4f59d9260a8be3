//! `gi info`: what a snapshot holds, in SI units.

use gi_analysis::snapshot::{Origin, Snapshot};
use std::path::PathBuf;

/// Summarise a snapshot written by gi or by SWIFT.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// The snapshot (HDF5).
    file: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

/// Minimum, maximum and mass-weighted mean of one field.
#[derive(Debug, serde::Serialize)]
struct Range {
    field: String,
    unit: String,
    min: f64,
    max: f64,
    mass_weighted_mean: f64,
}

#[derive(Debug, serde::Serialize)]
struct Summary {
    file: String,
    code: String,
    time_s: f64,
    particles: usize,
    total_mass_kg: f64,
    materials: Vec<(String, i32, usize)>,
    fields: Vec<Range>,
    warnings: Vec<String>,
}

fn range(field: &str, unit: &str, values: &[f64], masses: &[f64], total: f64) -> Range {
    let (mut min, mut max, mut mean) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for (v, m) in values.iter().zip(masses) {
        min = min.min(*v);
        max = max.max(*v);
        mean += v * m / total;
    }
    Range {
        field: field.into(),
        unit: unit.into(),
        min,
        max,
        mass_weighted_mean: mean,
    }
}

pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let snap = Snapshot::read(&args.file)?;
    let p = &snap.particles;
    let total: f64 = p.masses_kg.iter().sum();
    let radius: Vec<f64> = p
        .positions_m
        .iter()
        .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
        .collect();
    let speed: Vec<f64> = p
        .velocities_m_s
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .collect();
    let mut fields = vec![
        range("radius", "m", &radius, &p.masses_kg, total),
        range("speed", "m/s", &speed, &p.masses_kg, total),
        range("mass", "kg", &p.masses_kg, &p.masses_kg, total),
        range("density", "kg/m^3", &p.densities_kg_m3, &p.masses_kg, total),
        range(
            "internal_energy",
            "J/kg",
            &p.internal_energies_j_kg,
            &p.masses_kg,
            total,
        ),
        range("pressure", "Pa", &p.pressures_pa, &p.masses_kg, total),
        range(
            "smoothing_length",
            "m",
            &p.smoothing_lengths_m,
            &p.masses_kg,
            total,
        ),
    ];
    if let Some(t) = &p.temperatures_k {
        fields.push(range("temperature", "K", t, &p.masses_kg, total));
    }
    let materials = snap
        .materials
        .materials()
        .iter()
        .map(|m| {
            let count = p.material_ids.iter().filter(|&&id| id == m.id).count();
            (m.name.clone(), m.id, count)
        })
        .collect();
    let summary = Summary {
        file: args.file.display().to_string(),
        code: match snap.origin {
            Origin::Gi => "gi".into(),
            Origin::Swift => "SWIFT".into(),
        },
        time_s: snap.time_s,
        particles: p.len(),
        total_mass_kg: total,
        materials,
        fields,
        warnings: snap.warnings.clone(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    println!("file       {}", summary.file);
    println!("written by {}", summary.code);
    println!("time       {:.6e} s", summary.time_s);
    println!("particles  {}", summary.particles);
    println!(
        "mass       {:.6e} kg ({:.4} Earth masses)",
        total,
        total / 5.972e24
    );
    for (name, id, count) in &summary.materials {
        println!("material   {name} (ID {id}): {count} particles");
    }
    println!(
        "{:<18} {:>14} {:>14} {:>14}  unit",
        "field", "min", "max", "mass mean"
    );
    for r in &summary.fields {
        println!(
            "{:<18} {:>14.6e} {:>14.6e} {:>14.6e}  {}",
            r.field, r.min, r.max, r.mass_weighted_mean, r.unit
        );
    }
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}
