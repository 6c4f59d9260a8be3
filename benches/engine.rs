//! `cargo bench --bench engine`: the engine's phases for a 0.997 M⊕ granite BALLIC planet at
//! N = 1e4, 1e5 and 1e6 on 1 and 2 threads. Throughput is particles per second, so the time
//! per particle is its inverse; parallel efficiency is t(1 thread) / (2 t(2 threads)).
//! Phases: tree build, smoothing lengths + density (with the paper's surface correction, and
//! with the linear surface estimator as `..._linear_surface`), hydro
//! forces (viscosity on), gravity (moments + walk at the default θ), one whole KDK step.
//! Set GI_BENCH_MAX_N to skip the larger planets (e.g. GI_BENCH_MAX_N=100000).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gi::engine::Simulation;
use gi::eos::MaterialTable;
use gi::gravity::{GravityTree, DEFAULT_OPENING_ANGLE};
use gi::ic::{generate, IcOptions, Method};
use gi::kernel::Kernel;
use gi::physics::Physics;
use gi::planet::{solve, PlanetSpec, EARTH_MASS_KG};
use gi::sph::forces::{hydro_forces, HydroInput, PressureForm, Viscosity};
use gi::sph::surface::{SurfaceCorrection, SurfaceEstimator};
use gi::sph::{smoothing_lengths_and_densities, DensityOptions};
use gi::tree::Tree;
use std::hint::black_box;

fn planet_sim(n: usize) -> Simulation {
    let t = MaterialTable::builtin();
    let granite = t.tillotson("granite", "test").unwrap().clone();
    let profile = solve(&PlanetSpec::isentropic(
        &[(granite, 1.0)],
        0.997 * EARTH_MASS_KG,
    ))
    .unwrap()
    .profile;
    let particles = generate(&profile, &IcOptions::new(Method::Ballic, n))
        .unwrap()
        .0;
    Simulation::new(particles, &t, Physics::default()).unwrap()
}

fn bench_engine(c: &mut Criterion) {
    let max_n: usize = std::env::var("GI_BENCH_MAX_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    for n in [10_000usize, 100_000, 1_000_000]
        .into_iter()
        .filter(|&n| n <= max_n)
    {
        let mut sim = planet_sim(n);
        let p = sim.state.particles.clone();
        let c_s = sim.state.sound_speed_m_s.clone();
        let mut g = c.benchmark_group(format!("engine_n{n}"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(p.len() as u64));
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            // The simulation keeps its particles in Morton order: the tree's order is theirs.
            let tree = Tree::build(&p.positions_m);
            assert!(tree.is_identity_order());
            g.bench_function(BenchmarkId::new("tree_build", threads), |b| {
                b.iter(|| pool.install(|| Tree::build(black_box(&p.positions_m))))
            });
            for (name, estimator) in [
                ("smoothing_length_and_density", SurfaceEstimator::Paper),
                (
                    "smoothing_length_and_density_linear_surface",
                    SurfaceEstimator::Linear,
                ),
            ] {
                let surface = SurfaceCorrection::new(Kernel::WendlandC2, estimator);
                g.bench_function(BenchmarkId::new(name, threads), |b| {
                    b.iter(|| {
                        pool.install(|| {
                            smoothing_lengths_and_densities(
                                &tree,
                                &p.smoothing_lengths_m,
                                80,
                                &p.masses_kg,
                                Kernel::WendlandC2,
                                DensityOptions {
                                    surface: Some(&surface),
                                    ..DensityOptions::default()
                                },
                            )
                        })
                    })
                });
            }
            g.bench_function(BenchmarkId::new("hydro_forces", threads), |b| {
                b.iter(|| {
                    pool.install(|| {
                        hydro_forces(&HydroInput {
                            pressure: PressureForm::Symmetric,
                            limiter: None,
                            tree: &tree,
                            velocities_m_s: &p.velocities_m_s,
                            masses_kg: &p.masses_kg,
                            h_m: &p.smoothing_lengths_m,
                            rho_kg_m3: &p.densities_kg_m3,
                            p_pa: &p.pressures_pa,
                            c_m_s: &c_s,
                            kernel: Kernel::WendlandC2,
                            viscosity: Some(Viscosity::default()),
                            signal_approach_weight: Physics::default().courant_approach_weight,
                            active: None,
                            balsara: None,
                        })
                    })
                })
            });
            let soft: Vec<f64> = p.smoothing_lengths_m.iter().map(|h| 0.5 * h).collect();
            g.bench_function(BenchmarkId::new("gravity", threads), |b| {
                b.iter(|| {
                    pool.install(|| {
                        GravityTree::new(&tree, &p.masses_kg, &soft)
                            .accelerations(DEFAULT_OPENING_ANGLE, None)
                    })
                })
            });
            g.bench_function(BenchmarkId::new("whole_step", threads), |b| {
                b.iter(|| pool.install(|| sim.step(1.0).unwrap()))
            });
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench_engine
}
criterion_main!(benches);
