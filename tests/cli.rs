//! The `gi` command as a user runs it: `gi eos` in its three forms, `gi info`, clear errors.

#[path = "../analysis/tests/common/skip.rs"]
mod skip;
#[path = "common/stopped.rs"]
mod stopped;

use std::path::Path;
use std::process::{Command, Output};

fn gi(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gi"))
        .args(args)
        .output()
        .expect("running gi")
}

/// Runs gi, requires success, and returns its standard output.
fn gi_stdout(args: &[&str]) -> String {
    let o = gi(args);
    assert!(o.status.success(), "gi {args:?}: {}", stderr(&o));
    stdout(&o)
}

/// Runs gi, requires success, and parses its standard output as JSON.
fn gi_json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&gi_stdout(args)).expect("gi printed JSON")
}

/// Runs `scene` into `out` with `gi sim`.
fn sim(scene: &Path, out: &Path) {
    gi_stdout(&[
        "sim",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Eq. A1 written out independently of the library, for granite (Table A1).
fn granite_a1(rho: f64, u: f64) -> f64 {
    let (rho0, a, b, big_a, big_b, u0) = (2700.0, 0.5, 1.3, 1.8e10, 1.8e10, 1.6e7);
    let eta = rho / rho0;
    let mu = eta - 1.0;
    (a + b / (u / (u0 * eta * eta) + 1.0)) * u * rho + big_a * mu + big_b * mu * mu
}

#[test]
fn eos_json_reports_the_state_in_si() {
    let v = gi_json(&[
        "eos",
        "--material",
        "granite",
        "--density",
        "3000",
        "--energy",
        "1e6",
        "--json",
    ]);
    let p = v["pressure"].as_f64().unwrap();
    let expected = granite_a1(3000.0, 1e6);
    assert!(
        (p - expected).abs() < 1e-12 * expected,
        "P = {p}, eq. A1 gives {expected}"
    );
    assert_eq!(v["region"], "I");
    let c = v["sound_speed"].as_f64().unwrap();
    // A compressed granite sound speed lies near the bulk value √(A/ρ0) ≈ 2.6 km/s.
    assert!(c > 2000.0 && c < 6000.0, "c = {c}");
    let t = v["temperature"].as_f64().unwrap();
    assert!(t > 0.0 && t < 1e6 / 790.0, "T = {t}");
}

#[test]
fn eos_human_output_names_units() {
    let s = gi_stdout(&[
        "eos",
        "--material",
        "granite",
        "--density",
        "1000",
        "--energy",
        "1e7",
    ]);
    for needle in ["Pa", "m/s", " K", "region       III"] {
        assert!(s.contains(needle), "missing {needle:?} in\n{s}");
    }
}

#[test]
fn eos_csv_table_covers_the_grid_and_every_region() {
    let s = gi_stdout(&[
        "eos",
        "--material",
        "granite",
        "--csv",
        "--density-range",
        "27,8100",
        "--energy-range",
        "1e3,1e8",
        "--points",
        "50",
    ]);
    let mut lines = s.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "density_kg_m3");
    assert_eq!(header[2], "pressure_pa");
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 2500);
    let mut seen = std::collections::BTreeSet::new();
    for r in &rows {
        let rho: f64 = r[0].parse().unwrap();
        let p: f64 = r[2].parse().unwrap();
        assert!(p >= 0.0 && p.is_finite());
        assert!((27.0 * 0.999999..=8100.0 * 1.000001).contains(&rho));
        if rho >= 2700.0 {
            assert_eq!(r[5], "I");
        }
        seen.insert(r[5].clone());
    }
    assert_eq!(seen.len(), 4, "regions seen: {seen:?}");
}

#[test]
fn eos_plot_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let plot = |name: &str, extra: &[&str]| {
        let path = dir.path().join(name);
        let args = [
            &[
                "eos",
                "--material",
                "granite",
                "--plot",
                path.to_str().unwrap(),
            ],
            extra,
        ];
        (gi(&args.concat()), path)
    };
    let (o, path) = plot("regions.png", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), (1000, 750));
    let range = ["--temperature-range", "300,1e5"];
    let (o, t_plane) = plot("t.png", &[&["--plane", "t-rho"][..], &range].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(&t_plane).unwrap().starts_with(b"\x89PNG"));
    // A temperature range without the T–ρ plane would be ignored: it is refused instead.
    let (o, _) = plot("refused.png", &range);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--plane t-rho"), "{}", stderr(&o));
}

#[test]
fn unknown_material_is_a_clear_error_listing_the_known_ones() {
    let o = gi(&[
        "eos",
        "--material",
        "granit",
        "--density",
        "3000",
        "--energy",
        "1e6",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("granit") && e.contains("granite, basalt, iron, ice, olivine, water"),
        "{e}"
    );
}

#[test]
fn user_materials_file_is_used_and_its_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("mats.toml");
    std::fs::write(
        &good,
        "[[material]]\nname = \"softrock\"\nid = 950\nsource = \"test\"\nrho0_kg_m3 = 2000.0\na = 0.5\nb = 1.0\n\
         a_pa = 1e10\nb_pa = 1e10\nu0_j_kg = 1e7\nus_j_kg = 3e6\nus2_j_kg = 1.5e7\nalpha = 5.0\nbeta = 5.0\ncv_j_kg_k = 800.0\n",
    )
    .unwrap();
    let v = gi_json(&[
        "eos",
        "--material",
        "softrock",
        "--materials-file",
        good.to_str().unwrap(),
        "--density",
        "2000",
        "--energy",
        "0",
        "--json",
    ]);
    assert_eq!(v["pressure"].as_f64().unwrap(), 0.0, "P(ρ0, 0) = 0");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[[material]]\nname = \"x\"\nid = 951\n").unwrap();
    let o = gi(&[
        "eos",
        "--material",
        "x",
        "--materials-file",
        bad.to_str().unwrap(),
        "--density",
        "1",
        "--energy",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("bad.toml") && e.contains("missing field"), "{e}");
}

#[test]
fn bad_numbers_are_rejected() {
    for args in [
        [
            "eos",
            "--material",
            "granite",
            "--density",
            "-5",
            "--energy",
            "1e6",
        ],
        [
            "eos",
            "--material",
            "granite",
            "--density",
            "3000",
            "--energy",
            "-1",
        ],
        [
            "eos",
            "--material",
            "granite",
            "--density",
            "NaN",
            "--energy",
            "1",
        ],
    ] {
        let o = gi(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains("must be"), "{}", stderr(&o));
    }
    let o = gi(&[
        "eos",
        "--material",
        "granite",
        "--csv",
        "--density-range",
        "8100,27",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("MIN < MAX"), "{}", stderr(&o));
}

/// A particle count no machine holds is refused before anything is allocated (it aborted
/// on a failed allocation), and a state whose pressure overflows is an error, not `inf`.
#[test]
fn impossible_particle_counts_and_overflowing_states_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("huge.toml");
    std::fs::write(
        &scene,
        "[run]\nend_time_s = 10.0\n[[body]]\nname = \"p\"\nmass_earth = 1.0\nparticles = 100000000000000\nlayers = [{ material = \"granite\", mass_fraction = 1.0 }]\n",
    )
    .unwrap();
    let run = tmp.path().join("run");
    let o = gi(&[
        "sim",
        scene.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    let planet = tmp.path().join("p.h5");
    let p = gi(&[
        "planet",
        "--layer",
        "granite:1.0",
        "--mass",
        "1",
        "--particles",
        "100000000000000",
        "--out",
        planet.to_str().unwrap(),
    ]);
    for (o, what) in [(&o, "huge.toml: the scene's planets"), (&p, "the planet")] {
        assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
        let e = stderr(o);
        assert!(
            e.contains(what) && e.contains("1.000e14 particles need about"),
            "{e}"
        );
        assert!(e.contains("GB of memory"), "{e}");
    }
    assert!(!run.exists() && !planet.exists());
    let o = gi(&[
        "eos",
        "--material",
        "granite",
        "--density",
        "1e300",
        "--energy",
        "1e300",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("beyond what the EOS evaluates"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn help_documents_units() {
    let o = gi(&["eos", "--help"]);
    let h = stdout(&o);
    for unit in ["kg/m³", "J/kg", "m/s"] {
        assert!(h.contains(unit), "gi eos --help lacks {unit}:\n{h}");
    }
    let o = gi(&["--help"]);
    let h = stdout(&o);
    for cmd in [
        "eos",
        "info",
        "sim",
        "planet",
        "analyze",
        "phase-plot",
        "converge",
    ] {
        assert!(h.contains(cmd), "gi --help lacks {cmd}");
    }
}

#[test]
fn info_reads_swift_and_names_bad_files() {
    let swift = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/swift/swift_impact_n14k_t5400s.hdf5");
    if swift.exists() {
        let v = gi_json(&["info", "--json", swift.to_str().unwrap()]);
        assert_eq!(v["particles"], 13_919);
        assert_eq!(v["code"], "SWIFT");
    } else {
        skip::skip_loudly(&format!("the SWIFT part: {} is absent", swift.display()));
    }
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.h5");
    std::fs::write(&junk, b"not hdf5 at all").unwrap();
    let o = gi(&["info", junk.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("junk.h5"), "{}", stderr(&o));
}

#[test]
fn planet_writes_ics_profile_and_swift_layout() {
    let dir = tempfile::tempdir().unwrap();
    let d = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    let o = gi(&[
        "planet",
        "--layer",
        "iron:0.3",
        "--layer",
        "basalt:0.7",
        "--mass",
        "0.5",
        "--particles",
        "5000",
        "--out",
        &d("p.h5"),
        "--profile-out",
        &d("p.csv"),
        "--plot",
        &d("p.png"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(d("p.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "r_m,m_kg,rho_kg_m3,P_Pa,u_J_kg,T_K,material"
    );
    assert!(csv.contains(",iron") && csv.contains(",basalt"));
    let snap = gi_analysis::snapshot::Snapshot::read(Path::new(&d("p.h5"))).unwrap();
    let profile = snap.profile.expect("the profile is stored in the snapshot");
    let total: f64 = snap.particles.masses_kg.iter().sum();
    assert!((total / (0.5 * 5.972e24) - 1.0).abs() < 1e-12);
    assert!((profile.mass_kg() / (0.5 * 5.972e24) - 1.0).abs() < 1e-12);
    // The paper's granite is not one of SWIFT's materials: refused, naming it and SWIFT's.
    let o = small_granite_planet(&d("refused.h5"), &["--format", "swift"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("granite (ID 151)") && err.contains("Til_granite (101)"),
        "{err}"
    );
    assert!(!Path::new(&d("refused.h5")).exists());
    // The SWIFT layout: box-centred coordinates and SWIFT's h.
    let o = gi(&[
        "planet",
        "--layer",
        "Til_granite:1.0",
        "--mass",
        "0.1",
        "--particles",
        "2000",
        "--out",
        &d("s.h5"),
        "--format",
        "swift",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let f = hdf5::File::open(d("s.h5")).unwrap();
    let b = f
        .group("Header")
        .unwrap()
        .attr("BoxSize")
        .unwrap()
        .read_raw::<f64>()
        .unwrap()[0];
    let g = f.group("PartType0").unwrap();
    for name in [
        "Coordinates",
        "Velocities",
        "Masses",
        "InternalEnergy",
        "SmoothingLength",
        "Density",
        "ParticleIDs",
        "MaterialIDs",
    ] {
        assert!(g.link_exists(name), "SWIFT ICs lack {name}");
    }
    let x = g.dataset("Coordinates").unwrap().read_raw::<f64>().unwrap();
    assert!(
        x.iter().all(|&c| c > 0.0 && c < b),
        "coordinates inside [0, BoxSize]"
    );
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    assert!(
        (mean / (0.5 * b) - 1.0).abs() < 1e-3,
        "the planet sits at the box centre"
    );
    // gi reads its own SWIFT export back, as it reads WoMa's and SEAGen's.
    let v = gi_json(&["info", "--json", &d("s.h5")]);
    assert_eq!(v["code"], "SWIFT");
    assert_eq!(v["particles"].as_u64().unwrap() as usize, x.len() / 3);
}

/// `gi ic-quality --json` of a 0.997 M⊕ granite planet made by `gi planet --method method`.
/// `gi planet` of a 0.1 M⊕ granite planet with 2000 particles written to `out`, with `extra`
/// arguments.
fn small_granite_planet(out: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "planet",
        "--layer",
        "granite:1.0",
        "--mass",
        "0.1",
        "--particles",
        "2000",
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    gi(&args)
}

fn granite_planet_quality(
    dir: &Path,
    method: &str,
    particles: usize,
    extra: &[&str],
) -> serde_json::Value {
    let out = dir.join(format!("{method}{}.h5", extra.concat()));
    let particles = particles.to_string();
    let mut args = vec![
        "planet",
        "--layer",
        "granite:1.0",
        "--mass",
        "0.997",
        "--particles",
        &particles,
        "--method",
        method,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = gi(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    gi_json(&["ic-quality", out.to_str().unwrap(), "--json"])
}

#[test]
fn ballic_is_quieter_than_lattice_and_random_shells() {
    let dir = tempfile::tempdir().unwrap();
    let mut std_of = std::collections::BTreeMap::new();
    for method in ["ballic", "lattice", "random"] {
        let v = granite_planet_quality(dir.path(), method, 20_000, &[]);
        let s = v["plain"]["interior"]["std"].as_f64().unwrap();
        println!("{method}: interior std {:.3} %", 100.0 * s);
        std_of.insert(method, s);
    }
    assert!(std_of["ballic"] < 0.5 * std_of["lattice"], "{std_of:?}");
    assert!(std_of["ballic"] < 0.2 * std_of["random"], "{std_of:?}");
}

/// Mean and RMS spread of the interior shells' mean δ (plain estimator) over the shells of more
/// than 600 particles, and the interior scatter, from `gi ic-quality --json`.
fn shell_oscillation(v: &serde_json::Value) -> (f64, f64, f64) {
    let plain = &v["plain"];
    let means: Vec<f64> = plain["shells"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| {
            s["interior"].as_bool().unwrap() && s["delta"]["particles"].as_u64().unwrap() > 600
        })
        .map(|s| s["delta"]["mean"].as_f64().unwrap())
        .collect();
    assert!(means.len() > 5, "{} shells", means.len());
    let mean = means.iter().sum::<f64>() / means.len() as f64;
    let spread =
        (means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / means.len() as f64).sqrt();
    (mean, spread, plain["interior"]["std"].as_f64().unwrap())
}

#[test]
fn tuned_radii_remove_the_shell_to_shell_oscillation() {
    // HEALPix allows 12 n_side² particles a shell, so shells at their mass midpoints have cells
    // alternately a little flat and a little tall, and their mean SPH density oscillates from
    // shell to shell. `--tune-radii` moves them until the quality report's estimator, computed
    // here independently of the sampled one the tuning used, is flat.
    let dir = tempfile::tempdir().unwrap();
    let plain = granite_planet_quality(dir.path(), "ballic", 20_000, &[]);
    let tuned = granite_planet_quality(dir.path(), "ballic", 20_000, &["--tune-radii"]);
    let (m0, s0, i0) = shell_oscillation(&plain);
    let (m1, s1, i1) = shell_oscillation(&tuned);
    println!(
        "mass midpoints: mean δ {:+.3} %, shell-to-shell {:.3} %, interior {:.3} %; tuned: {:+.3} %, {:.3} %, {:.3} %",
        100.0 * m0,
        100.0 * s0,
        100.0 * i0,
        100.0 * m1,
        100.0 * s1,
        100.0 * i1
    );
    assert!(s1 < 0.2 * s0, "shell-to-shell {s0} → {s1}");
    assert!(s1 < 0.002, "shell-to-shell {s1}");
    assert!(i1 < i0, "interior scatter {i0} → {i1}");
    // The shells keep δ's mean at the estimator's own bias, not at a level they drifted to.
    assert!((m1 - m0).abs() < 0.002, "mean δ {m0} → {m1}");
}

#[test]
fn matched_density_is_quiet_in_the_quality_report() {
    // `--match-density` moves every particle on its own copy of the estimator; the quality
    // report recomputes the density from the written file and measures the whole interior,
    // the particles near the surface included.
    let dir = tempfile::tempdir().unwrap();
    let plain = granite_planet_quality(dir.path(), "ballic", 20_000, &[]);
    let matched = granite_planet_quality(dir.path(), "ballic", 20_000, &["--match-density"]);
    let figure = |v: &serde_json::Value, estimator: &str, set: &str, key: &str| {
        v[estimator][set][key].as_f64().unwrap()
    };
    let (s0, s1) = (
        figure(&plain, "plain", "interior", "std"),
        figure(&matched, "plain", "interior", "std"),
    );
    let (m0, m1) = (
        figure(&plain, "plain", "interior", "mean"),
        figure(&matched, "plain", "interior", "mean"),
    );
    let (r0, r1) = (
        plain["plain"]["radial_scatter"].as_f64().unwrap(),
        matched["plain"]["radial_scatter"].as_f64().unwrap(),
    );
    let outer = figure(&matched, "linear_corrected", "outer_shell", "mean");
    println!(
        "interior std {:.3} % → {:.3} %, mean {:+.3} % → {:+.3} %, shell-to-shell {:.3} % → {:.3} %; outermost shell (linear) {:+.2} %",
        100.0 * s0,
        100.0 * s1,
        100.0 * m0,
        100.0 * m1,
        100.0 * r0,
        100.0 * r1,
        100.0 * outer
    );
    assert!(s1 < 0.25 * s0 && s1 < 0.003, "interior std {s0} → {s1}");
    assert!(r1 < 0.25 * r0, "shell-to-shell {r0} → {r1}");
    // The level stays at the kernel's own bias, and the surface stays where the free-surface
    // estimator puts it.
    assert!((m1 - m0).abs() < 0.002, "mean δ {m0} → {m1}");
    assert!(outer.abs() < 0.03, "outermost shell {outer}");
    // One placement refinement at a time.
    let o = small_granite_planet(
        dir.path().join("x.h5").to_str().unwrap(),
        &["--match-density", "--balance-forces"],
    );
    assert!(
        !o.status.success() && stderr(&o).contains("--match-density"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn balanced_forces_show_in_the_quality_report() {
    // `ic-quality --forces` groups particles by radius and recomputes the accelerations: an
    // independent check of `planet --balance-forces`, which works shell by shell.
    let dir = tempfile::tempdir().unwrap();
    let forces = |extra: &[&str]| {
        let out = dir.path().join(format!("p{}.h5", extra.concat()));
        let mut args = vec![
            "planet",
            "--layer",
            "granite:1.0",
            "--mass",
            "0.997",
            "--particles",
            "10000",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = gi(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v = gi_json(&["ic-quality", out.to_str().unwrap(), "--json", "--forces"]);
        let f = &v["radial_forces"];
        (
            f["interior_rms_per_g"].as_f64().unwrap(),
            f["interior_max_per_g"].as_f64().unwrap(),
            f["interior_mean_per_g"].as_f64().unwrap(),
        )
    };
    let (plain, balanced) = (forces(&[]), forces(&["--balance-forces"]));
    let settled = forces(&["--settle-iterations", "8"]);
    println!(
        "<a_r>/g RMS, largest, mean: mass midpoints {plain:?}, balanced {balanced:?}, settled {settled:?}"
    );
    assert!(balanced.0 < 0.2 * plain.0, "{plain:?} → {balanced:?}");
    assert!(balanced.1 < 0.5 * plain.1, "{plain:?} → {balanced:?}");
    // The balanced planet's shells still pull inwards together (its breathing mode); the
    // settling's coarse step takes that out.
    assert!(balanced.2 < -0.002, "{balanced:?}");
    assert!(
        settled.2.abs() < 0.2 * balanced.2.abs(),
        "{settled:?} against {balanced:?}"
    );
    // Without --forces the report carries no force section.
    let p = dir.path().join("p.h5");
    let v = gi_json(&["ic-quality", p.to_str().unwrap(), "--json"]);
    assert!(v.get("radial_forces").is_none());
    // Lattice planets have no shells to balance.
    let o = small_granite_planet(
        p.to_str().unwrap(),
        &["--method", "lattice", "--balance-forces"],
    );
    assert!(
        !o.status.success() && stderr(&o).contains("--balance-forces"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn linear_surface_estimator_puts_the_outermost_shell_at_the_model_density() {
    // The paper's correction reads the planet's density gradient as missing volume and
    // overshoots in the outermost shell (its §3, under Fig. 4); the linear estimator places
    // the surface geometrically and fits the gradient, and leaves the interior alone.
    let dir = tempfile::tempdir().unwrap();
    let v = granite_planet_quality(dir.path(), "ballic", 20_000, &[]);
    let get = |estimator: &str, set: &str, stat: &str| v[estimator][set][stat].as_f64().unwrap();
    let (plain, paper, linear) = (
        get("plain", "outer_shell", "mean"),
        get("paper_corrected", "outer_shell", "mean"),
        get("linear_corrected", "outer_shell", "mean"),
    );
    println!(
        "outermost shell: plain {:+.2} %, paper {:+.2} %, linear {:+.2} %",
        100.0 * plain,
        100.0 * paper,
        100.0 * linear
    );
    assert!(plain < -0.15, "plain {plain}");
    assert!(paper > 0.1, "paper {paper}");
    assert!(linear.abs() < 0.03, "linear {linear}");
    for stat in ["mean", "std"] {
        let (a, b) = (
            get("plain", "interior", stat),
            get("linear_corrected", "interior", stat),
        );
        assert!(
            (a - b).abs() < 1e-5,
            "interior {stat}: plain {a}, linear {b}"
        );
    }
    assert_eq!(v["linear_fallbacks"].as_u64(), Some(0));
}

#[test]
fn planet_names_its_lattice_centre() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.h5");
    let o = small_granite_planet(out.to_str().unwrap(), &["--centre", "lattice"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("centre:"))
        .unwrap_or_else(|| panic!("no centre line in {text}"));
    // Of the 2000 particles' coarse shells, at most a tenth.
    let n: usize = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!((50..=200).contains(&n), "{line}");
    let snap = gi_analysis::snapshot::Snapshot::read(&out).unwrap();
    let at_centre = snap
        .particles
        .positions_m
        .iter()
        .filter(|x| **x == [0.0; 3])
        .count();
    assert_eq!(at_centre, 1, "the lattice has a site at the centre");
}

#[test]
fn planet_input_errors_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    let o = gi(&["planet", "--layer", "granit:1.0", "--mass", "1"]);
    assert!(
        stderr(&o).contains("unknown material 'granit'"),
        "{}",
        stderr(&o)
    );
    let o = gi(&[
        "planet",
        "--layer",
        "iron:0.3",
        "--layer",
        "basalt:0.6",
        "--mass",
        "1",
    ]);
    assert!(stderr(&o).contains("sum to"), "{}", stderr(&o));
    let o = gi(&[
        "planet",
        "--layer",
        "iron:0.3:hot",
        "--layer",
        "basalt:0.7",
        "--mass",
        "1",
    ]);
    assert!(
        stderr(&o).contains("unknown thermal profile 'hot'"),
        "{}",
        stderr(&o)
    );
    let o = gi(&["planet", "--layer", "granite:1", "--mass", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    let o = small_granite_planet(
        dir.path().join("r.h5").to_str().unwrap(),
        &["--method", "random", "--centre", "lattice"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("lattice centre replaces BALLIC's innermost shells"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("r.h5").exists());
    // Placement options without a file to place into are refused, not ignored.
    let o = gi(&[
        "planet",
        "--layer",
        "granite:1",
        "--mass",
        "0.1",
        "--settle-iterations",
        "8",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--out"), "{}", stderr(&o));
}

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

#[test]
fn analyze_bound_and_disc_read_swift_snapshots() {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/swift/swift_impact_n14k_t5400s.hdf5");
    if !shared.exists() {
        skip::skip_loudly(&format!(
            "the full SWIFT snapshot: {} is absent",
            shared.display()
        ));
    }
    let files = [fixture("swift_impact_n200.hdf5"), shared];
    for f in files.iter().filter(|f| f.exists()) {
        let a = gi_json(&[
            "analyze",
            "bound",
            "--json",
            f.to_str().unwrap(),
            "--impactor-ids",
            "12334..",
        ]);
        let b = &a["bound"];
        let t = &b["totals"];
        let sum = [
            "remnant_kg",
            "second_remnant_kg",
            "orbiting_kg",
            "escaping_kg",
        ]
        .iter()
        .map(|k| t[k].as_f64().unwrap())
        .sum::<f64>();
        let info = gi_json(&["info", "--json", f.to_str().unwrap()]);
        let total = info["total_mass_kg"].as_f64().unwrap();
        assert!(
            ((sum - total) / total).abs() < 1e-9,
            "{}: fates hold {sum:e} of {total:e} kg",
            f.display()
        );
        assert!(b["largest"]["converged"].as_bool().unwrap());
        assert!(
            b["largest"]["mass_kg"].as_f64().unwrap() > 0.5 * total,
            "the planet holds most mass"
        );
        // The target's mass is known from the impactor's IDs, so the regime is decided.
        assert!(a["outcome"]["target_mass_kg"].as_f64().unwrap() < total);
        assert_ne!(a["outcome"]["regime"].as_str().unwrap(), "undetermined");
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("disc.png");
        let d = gi_json(&[
            "analyze",
            "disc",
            "--json",
            f.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
        ]);
        let m_disc = d["disc_mass_kg"].as_f64().unwrap();
        assert!(m_disc >= 0.0 && m_disc < total);
        // SWIFT's files carry no temperature: the disc's is from each particle's EOS.
        assert!(m_disc > 0.0, "{}: no disc", f.display());
        let t_disc = d["mean_temperature_k"]
            .as_f64()
            .expect("a disc temperature");
        assert!(t_disc > 0.0 && t_disc < 1e6, "disc at {t_disc} K");
        let profile_mass: f64 = d["profile"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["mass_kg"].as_f64().unwrap())
            .sum();
        assert!(
            (profile_mass - m_disc).abs() <= 1e-9 * total,
            "bins hold the disc"
        );
        if m_disc > 0.0 {
            assert!(std::fs::metadata(&png).unwrap().len() > 1000);
        }
    }
    // Two discs in one figure (the paper's Fig. 11): both reported, in order, as one array.
    let dir = tempfile::tempdir().unwrap();
    let (one, other) = (
        fixture("swift_impact_n200.hdf5"),
        dir.path().join("other.h5"),
    );
    // A copy (written by the file system, not by this process's HDF5 library, whose file
    // lock a gi process can find still held): the same disc.
    std::fs::copy(&one, &other).unwrap();
    let png = dir.path().join("discs.png");
    let both = gi_json(&[
        "analyze",
        "disc",
        one.to_str().unwrap(),
        "--compare",
        other.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
        "--json",
    ]);
    let both = both.as_array().expect("one report per snapshot");
    assert_eq!(both.len(), 2);
    assert!(both[0]["disc_mass_kg"].as_f64().unwrap() > 0.0);
    assert_eq!(both[0], both[1], "one disc read twice");
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    let o = gi(&[
        "analyze",
        "disc",
        one.to_str().unwrap(),
        "--compare",
        dir.path().to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is a run directory"), "{}", stderr(&o));
    // Two runs against time in one figure (the discs of Figs. 11 and 12 over the run): each
    // run's rows, in order, as an array; a snapshot after a run directory is refused.
    let runs: Vec<std::path::PathBuf> = ["run_a", "run_b"]
        .iter()
        .map(|name| {
            let run = dir.path().join(name);
            std::fs::create_dir(&run).unwrap();
            std::fs::copy(&one, run.join("snap_0000.h5")).unwrap();
            run
        })
        .collect();
    let series_png = dir.path().join("series.png");
    let series = gi_json(&[
        "analyze",
        "disc",
        runs[0].to_str().unwrap(),
        "--compare",
        runs[1].to_str().unwrap(),
        "--plot",
        series_png.to_str().unwrap(),
        "--json",
    ]);
    let series = series.as_array().expect("one entry per run");
    assert_eq!(series.len(), 2);
    assert_eq!(
        series[0]["run"].as_str().unwrap(),
        runs[0].to_str().unwrap()
    );
    assert_eq!(series[0]["rows"].as_array().unwrap().len(), 1);
    let row = |k: usize| {
        let mut r = series[k]["rows"][0].clone();
        r.as_object_mut().unwrap().remove("snapshot");
        r
    };
    assert_eq!(
        row(0),
        row(1),
        "one run read twice, but for the file's path"
    );
    assert_eq!(
        series[0]["rows"][0]["disc_mass_kg"].as_f64().unwrap(),
        both[0]["disc_mass_kg"].as_f64().unwrap(),
        "the series row is the snapshot's disc"
    );
    assert!(std::fs::metadata(&series_png).unwrap().len() > 10_000);
    let o = gi(&[
        "analyze",
        "disc",
        runs[0].to_str().unwrap(),
        "--compare",
        one.to_str().unwrap(),
        "--plot",
        series_png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is a snapshot"), "{}", stderr(&o));
    // A reader that has gone (`| head -1`) ends gi quietly, without a panic: the read end is
    // closed before gi (which first reads the snapshot) prints.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_gi"))
        .args([
            "analyze",
            "disc",
            fixture("swift_impact_n200.hdf5").to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
    let o = gi(&["analyze", "bound", "/nonexistent/snap.h5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/snap.h5"));
}

#[test]
fn phase_plot_and_render_write_pictures_or_say_why_not() {
    let dir = tempfile::tempdir().unwrap();
    let snap = fixture("swift_impact_n200.hdf5");
    let s = snap.to_str().unwrap();
    let out = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let text = gi_stdout(&[
        "phase-plot",
        s,
        "--region",
        "all",
        "--out",
        &out("phase.png"),
    ]);
    assert!(text.contains("below the cold curve"), "{text}");
    let text = gi_stdout(&["phase-plot", s, "--plane", "t-rho", "--out", &out("t.png")]);
    assert!(text.contains("T–ρ plane"), "{text}");
    for material in ["Til_iron", "Til_granite"] {
        let png = std::fs::metadata(out(&format!("t_{material}.png"))).unwrap();
        assert!(png.len() > 1000, "{text}");
    }
    let o = gi(&[
        "render",
        s,
        "--field",
        "temperature",
        "--out",
        &out("t.png"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("no Temperatures; each particle's is its material's EOS"));
    for field in ["density", "u", "material"] {
        gi_stdout(&[
            "render",
            s,
            "--field",
            field,
            "--out",
            &out(&format!("{field}.png")),
        ]);
        assert!(
            std::fs::metadata(out(&format!("{field}.png")))
                .unwrap()
                .len()
                > 1000
        );
    }
    gi_stdout(&["render", s, "--project", "y", "--out", &out("proj.png")]);
    // The paper's Fig. 9: density 0 to 2.7 g cm⁻³ on a linear scale, and a zoom on the arm.
    let fig9 = ["--range", "0,2700", "--scale", "linear", "--zoom", "arm"];
    gi_stdout(&[&["render", s, "--out", &out("arm.png")], &fig9[..]].concat());
    assert!(std::fs::metadata(out("arm.png")).unwrap().len() > 1000);
    // A region of one particle is framed by its support.
    let one = fixture("gi_sample_v1.h5");
    gi_stdout(&[
        "render",
        one.to_str().unwrap(),
        "--zoom",
        "remnant",
        "--out",
        &out("one.png"),
    ]);
    for (bad, says) in [
        (&["--width=-1"][..], "--width"),
        (&["--range", "0,2700"][..], "0 < LO < HI on a log scale"),
        (&["--range", "0,2700,1"][..], "2 comma-separated numbers"),
        (&["--centre", "1,x,2"][..], "\"x\" is not a finite number"),
    ] {
        let o = gi(&[&["render", s, "--out", &out("bad.png")], bad].concat());
        assert_eq!(o.status.code(), Some(2));
        assert!(stderr(&o).contains(says), "{bad:?}: {}", stderr(&o));
    }
}

#[test]
fn view_and_converge_read_run_directories() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for d in [&a, &b] {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::copy(fixture("swift_impact_n200.hdf5"), a.join("snap_0000.h5")).unwrap();
    std::fs::copy(fixture("swift_impact_n200.hdf5"), b.join("snap_0000.h5")).unwrap();
    std::fs::copy(fixture("swift_impact_n200.hdf5"), b.join("snap_0001.h5")).unwrap();
    let rrd = dir.path().join("run.rrd");
    gi_stdout(&["view", b.to_str().unwrap(), "--save", rrd.to_str().unwrap()]);
    let c = gi_analysis::recording::contents(&rrd).unwrap();
    assert_eq!(c.rows.get("particles"), Some(&2));
    let report = dir.path().join("report");
    let md = gi_stdout(&[
        "converge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
    ]);
    // The same snapshot twice: no difference beyond what the runs resolve, and two runs
    // measure no order.
    assert!(
        md.contains("at the resolution limit")
            && !md.contains("**not converged**")
            && md.contains("two runs: no order can be measured"),
        "{md}"
    );
    assert!(report.join("report.md").exists());
}

#[test]
fn ballic_planet_stays_quieter_than_a_lattice_planet() {
    // The paper's Fig. 2, CI-sized: 0.1 M⊕ granite, 2000 particles, 30 simulated minutes.
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for method in ["ballic", "lattice"] {
        let scene = dir.path().join(format!("{method}.toml"));
        std::fs::write(
            &scene,
            format!(
                "[run]\nend_time_s = 1800.0\nsnapshot_interval_s = 1800.0\n[physics]\nenergy = \"isph\"\n[[body]]\nname = \"planet\"\nmass_earth = 0.1\nparticles = 2000\nmethod = \"{method}\"\nlayers = [{{ material = \"granite\", mass_fraction = 1.0 }}]\n"
            ),
        )
        .unwrap();
        let out = dir.path().join(method);
        sim(&scene, &out);
        runs.push(out);
    }
    let png = dir.path().join("vrms.png");
    let v = gi_json(&[
        "analyze",
        "log",
        runs[0].to_str().unwrap(),
        runs[1].to_str().unwrap(),
        "--json",
        "--plot",
        png.to_str().unwrap(),
    ]);
    let (ballic, lattice) = (
        v[0]["v_rms_max_m_s"].as_f64().unwrap(),
        v[1]["v_rms_max_m_s"].as_f64().unwrap(),
    );
    println!("max v_RMS over 30 min: BALLIC {ballic:.1} m/s, lattice {lattice:.1} m/s");
    // A planet at rest keeps its centre of mass nearly at rest, and the log says how nearly:
    // measured 5.6e-4 (BALLIC) and 7.9e-4 (lattice) of the run's largest v_RMS.
    for r in v.as_array().unwrap() {
        let dv = r["com_velocity_change_max_m_s"].as_f64().unwrap();
        let v_max = r["v_rms_max_m_s"].as_f64().unwrap();
        println!(
            "{}: centre-of-mass velocity moved by at most {dv:.3e} m/s",
            r["run"]
        );
        assert!(
            dv > 0.0 && dv < 2.5e-3 * v_max,
            "{dv} m/s against v_RMS {v_max} m/s"
        );
    }
    assert!(
        ballic < 0.5 * lattice,
        "BALLIC {ballic} m/s vs lattice {lattice} m/s"
    );
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
}

/// A 0.1 M⊕ granite planet of 1000 particles, classic SPH, global steps, snapshots every
/// 300 s to `end_s`, written to DIR/planet.toml.
fn small_planet_scene(dir: &std::path::Path, end_s: f64) -> std::path::PathBuf {
    let scene = dir.join("planet.toml");
    std::fs::write(
        &scene,
        format!("[run]\nend_time_s = {end_s}\nsnapshot_interval_s = 300.0\ntime_steps = \"global\"\n[physics]\nenergy = \"classic\"\n[[body]]\nname = \"planet\"\nmass_earth = 0.1\nparticles = 1000\nlayers = [{{ material = \"granite\", mass_fraction = 1.0 }}]\n"),
    )
    .unwrap();
    scene
}

#[test]
fn cost_sweeps_knobs_resumes_and_refuses_unknown_ones() {
    let dir = tempfile::tempdir().unwrap();
    let scene = small_planet_scene(dir.path(), 600.0);
    let out = dir.path().join("cost");
    let args = [
        "cost",
        scene.to_str().unwrap(),
        "--vary",
        "courant=0.6,0.3,0.15",
        "--reference",
        "courant=0.15",
        "--until",
        "600",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    let v = gi_json(&args);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    let (coarse, fine) = (0, 2);
    let drift = |k: usize| rows[k]["energy_drift"].as_f64().unwrap().abs();
    let steps = |k: usize| rows[k]["steps"].as_u64().unwrap();
    println!(
        "courant 0.6: {} steps, drift {:.2e}; 0.15: {} steps, drift {:.2e}",
        steps(coarse),
        drift(coarse),
        steps(fine),
        drift(fine)
    );
    assert!(
        steps(fine) > 3 * steps(coarse),
        "a smaller Courant factor takes more steps"
    );
    assert!(drift(fine) < drift(coarse), "and conserves energy better");
    // Each setting's remnant mass against the reference's, relative to it.
    let remnant = |k: usize| rows[k]["remnant_mass_kg"].as_f64().unwrap();
    let error = rows[coarse]["remnant_mass_error"].as_f64().unwrap();
    assert!(
        (error - (remnant(coarse) - remnant(fine)) / remnant(fine)).abs() < 1e-12,
        "remnant mass error {error}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("`courant=0.15` (reference)"));
    assert!(
        report.contains("`courant=0.3` (the scene's own)")
            && report.matches("(the scene's own)").count() == 1,
        "the default Courant factor is marked, and only it"
    );
    assert!(out.join("energy_drift_vs_wall.png").exists());
    // Resumed: the kept results come back unchanged.
    let again = gi_json(&args);
    assert_eq!(again, v);
    let o = gi(&[
        "cost",
        scene.to_str().unwrap(),
        "--vary",
        "theta=0.5",
        "--until",
        "10",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("unknown knob 'theta'") && stderr(&o).contains("opening_angle"));
}

#[test]
fn cost_reports_scaling_with_particles_and_threads() {
    let dir = tempfile::tempdir().unwrap();
    // Cut at 200 s, off the 300 s cadence: the state measured is the one at the cut.
    let scene = small_planet_scene(dir.path(), 600.0);
    let out = dir.path().join("cost");
    let v = gi_json(&[
        "cost",
        scene.to_str().unwrap(),
        "--vary",
        "particles=0.5,1,2",
        "--vary",
        "threads=1,2",
        "--reference",
        "particles=2,threads=2",
        "--until",
        "200",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 6);
    for r in rows {
        let setting = r["setting"].as_str().unwrap();
        let threads = r["threads"].as_u64().unwrap();
        assert!(
            setting.ends_with(&format!("threads={threads}")),
            "{setting}"
        );
        assert_eq!(r["simulated_s"].as_f64().unwrap(), 200.0);
        let l_drift = r["angular_momentum_drift"]
            .as_f64()
            .expect("a finite L drift");
        assert!(
            l_drift != 0.0 && l_drift.abs() < 1e-2,
            "{setting}: L drift {l_drift}"
        );
        let (wall, setup) = (
            r["wall_s"].as_f64().unwrap(),
            r["setup_wall_s"].as_f64().unwrap(),
        );
        assert!(
            setup > 0.0 && setup < wall,
            "{setting}: set-up {setup} s of {wall} s"
        );
        assert!(
            r["rankine_hugoniot_error"].is_null(),
            "a planet has no jump"
        );
    }
    let n = |k: usize| rows[k]["particles"].as_u64().unwrap();
    assert!(
        n(0) < n(2) && n(2) < n(4),
        "particles 0.5, 1, 2: {} {} {}",
        n(0),
        n(2),
        n(4)
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    println!("{report}");
    // One N-scaling row per thread count, one efficiency row per setting.
    let section = |title: &str| {
        let start = report
            .find(title)
            .unwrap_or_else(|| panic!("no '{title}' section"));
        report[start..]
            .lines()
            .skip(1)
            .skip_while(|l| !l.starts_with("|---"))
            .skip(1)
            .take_while(|l| l.starts_with('|'))
            .count()
    };
    assert_eq!(section("## Scaling with N"), 2);
    assert_eq!(section("## Scaling with threads"), 6);
}

#[test]
fn cost_measures_slabs_against_rankine_hugoniot() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slabs.toml");
    let body = |name: &str, sign: f64| {
        format!(
            "[[body]]\nname = \"{name}\"\nmaterial = \"granite\"\nlattice = {{ shape = \"box\", size_m = [2e4, 4e4, 4e4], spacing_m = 1e3, density_kg_m3 = 2700.0, energy_j_kg = 1e5 }}\nposition_m = [{}, 0.0, 0.0]\nvelocity_m_s = [{}, 0.0, 0.0]\n",
            sign * 1e4,
            -sign * 2000.0
        )
    };
    std::fs::write(
        &scene,
        format!(
            "[run]\nend_time_s = 2.3\nsnapshot_interval_s = 0.46\ntime_steps = \"global\"\n[physics]\ngravity = \"none\"\nenergy = \"classic\"\n{}{}",
            body("left", -1.0),
            body("right", 1.0)
        ),
    )
    .unwrap();
    let out = dir.path().join("cost");
    let v = gi_json(&[
        "cost",
        scene.to_str().unwrap(),
        "--vary",
        "courant=0.3",
        "--reference",
        "courant=0.3",
        "--until",
        "2.3",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let rh = v[0]["rankine_hugoniot_error"]
        .as_f64()
        .expect("slabs have a jump");
    println!("4 km/s slabs, 40 spacings wide: largest Rankine–Hugoniot error {rh:.3e}");
    assert!(rh > 0.0 && rh < 0.05, "Rankine–Hugoniot error {rh}");
    assert!(out.join("rankine_hugoniot_error_vs_wall.png").exists());
    assert!(
        v[0]["remnant_mass_kg"].is_null() && v[0]["remnant_mass_error"].is_null(),
        "no bound mass without self-gravity"
    );
    // The same run through `gi analyze slabs`: the same largest error, and the figure.
    let run = out.join("courant_0.3");
    let png = dir.path().join("profiles.png");
    let a = gi_json(&[
        "analyze",
        "slabs",
        run.to_str().unwrap(),
        "--json",
        "--plot",
        png.to_str().unwrap(),
    ]);
    let largest = [
        "density_kg_m3",
        "pressure_pa",
        "energy_j_kg",
        "front_speed_lab_m_s",
    ]
    .map(|k| a[k]["relative_error"].as_f64().unwrap().abs())
    .into_iter()
    .fold(0.0, f64::max);
    assert!(
        (largest - rh).abs() <= 1e-12,
        "analyze slabs {largest} vs cost {rh}"
    );
    let rho = &a["density_kg_m3"];
    let (sph, want) = (
        rho["sph"].as_f64().unwrap(),
        rho["rankine_hugoniot"].as_f64().unwrap(),
    );
    assert!(
        want > 2700.0 && (sph / want - 1.0).abs() < 0.05,
        "ρ {sph} vs {want}"
    );
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // A run that is not a slab collision is refused, naming the snapshot.
    let planet = dir.path().join("planet");
    sim(&small_planet_scene(dir.path(), 300.0), &planet);
    let o = gi(&["analyze", "slabs", planet.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("snap_0000.h5") && stderr(&o).contains("not a slab collision"),
        "{}",
        stderr(&o)
    );
}

/// The small planet scene (to 600 s) run to 300 s only, in DIR/run.
fn half_run(dir: &Path) -> std::path::PathBuf {
    let scene = small_planet_scene(dir, 600.0);
    let run = dir.join("run");
    gi_stdout(&[
        "sim",
        scene.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
        "--until",
        "300",
    ]);
    run
}

#[test]
fn a_run_whose_output_is_not_a_terminal_reports_each_snapshot_on_a_line() {
    // Under nohup or a batch system the progress bar draws nothing; a line per snapshot
    // shows how far the run has come.
    let dir = tempfile::tempdir().unwrap();
    let scene = small_planet_scene(dir.path(), 600.0);
    let run = dir.path().join("run");
    let o = gi(&[
        "sim",
        scene.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    for (k, t) in [(1, "3.000000e2"), (2, "6.000000e2")] {
        let snapshot = run.join(format!("snap_000{k}.h5")).display().to_string();
        assert!(
            err.lines()
                .any(|l| l.starts_with(&format!("t = {t} s after ")) && l.ends_with(&snapshot)),
            "no line for {snapshot}:\n{err}"
        );
    }
}

#[test]
fn restart_continues_in_its_own_directory_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let run = half_run(dir.path());
    let run_s = run.to_str().unwrap();
    let out = gi_stdout(&["sim", "--restart", run_s]);
    assert!(
        out.contains(&run.join("log.csv").display().to_string()),
        "the report must name the restarted run's log:\n{out}"
    );
    assert!(
        run.join("snap_0002.h5").exists(),
        "the restart reached 600 s"
    );
}

#[test]
fn a_run_killed_outright_resumes_from_its_wall_clock_checkpoint_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    // A run far longer than the test, with no snapshot after t = 0: only the wall-clock
    // cadence (every step, at 0 s) writes checkpoints.
    let scene = dir.path().join("long.toml");
    std::fs::write(
        &scene,
        std::fs::read_to_string(small_planet_scene(dir.path(), 1e6))
            .unwrap()
            .replace("snapshot_interval_s = 300.0", "snapshot_interval_s = 1e6"),
    )
    .unwrap();
    let (killed, whole) = (dir.path().join("killed"), dir.path().join("whole"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_gi"))
        .args(["sim", scene.to_str().unwrap(), "--out"])
        .arg(&killed)
        .args(["--checkpoint-wall-s", "0"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let checkpoint = killed.join("checkpoint.h5");
    let steps_kept = || {
        gi::run::checkpoint::read(&checkpoint)
            .map(|c| c.progress.steps)
            .unwrap_or(0)
    };
    let waited = std::time::Instant::now();
    while steps_kept() < 3 && waited.elapsed().as_secs() < 300 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL: no handler runs, nothing is flushed
    child.wait().unwrap();
    let kept = gi::run::checkpoint::read(&checkpoint).unwrap();
    assert!(
        kept.progress.steps >= 3 && kept.progress.next_snapshot == 1,
        "checkpoints between snapshots: {:?}",
        kept.progress
    );
    // Restarted, it ends where a run never killed does, bit for bit, log and particles.
    let until = format!("{}", kept.state.time_s + 200.0);
    gi_stdout(&[
        "sim",
        "--restart",
        killed.to_str().unwrap(),
        "--until",
        &until,
    ]);
    gi_stdout(&[
        "sim",
        scene.to_str().unwrap(),
        "--out",
        whole.to_str().unwrap(),
        "--until",
        &until,
    ]);
    let log = |run: &Path| std::fs::read_to_string(run.join("log.csv")).unwrap();
    assert_eq!(log(&killed), log(&whole), "the logs differ");
    let end = |run: &Path| gi::run::checkpoint::read(&run.join("checkpoint.h5")).unwrap();
    let (a, b) = (end(&killed), end(&whole));
    assert!(a.state.time_s == b.state.time_s && a.particles == b.particles);
}

#[test]
fn converge_reports_three_resolutions_of_the_builtin_impact_with_every_column_explained() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (k, factor) in [1usize, 2, 4].into_iter().enumerate() {
        let scene = dir.path().join(format!("impact_{k}.toml"));
        let text = gi::scene::BUILTIN_SCENE
            .replace("end_time_s = 7200.0", "end_time_s = 1800.0")
            .replace(
                "snapshot_interval_s = 1800.0",
                "snapshot_interval_s = 900.0",
            )
            .replace(
                "particles = 20000",
                &format!("particles = {}", 1000 * factor),
            )
            .replace("particles = 2000", &format!("particles = {}", 100 * factor));
        std::fs::write(&scene, text).unwrap();
        let out = dir.path().join(format!("run_{k}"));
        sim(&scene, &out);
        runs.push(out);
    }
    let report = dir.path().join("report");
    let v = gi_json(&[
        "converge",
        runs[2].to_str().unwrap(),
        runs[0].to_str().unwrap(),
        runs[1].to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
        "--json",
    ]);
    let times = v.as_array().unwrap();
    assert_eq!(times.len(), 3, "t = 0, 900 and 1800 s in every run");
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    println!("{md}");
    for explained in [
        "**N = …**",
        "**relative difference, finest two**",
        "**resolution floor**",
        "**observed order p**",
        "**verdict**",
        "Snapshot times matched",
        "Particles identified in each run",
        "impactor remnant is the second most massive self-bound clump",
    ] {
        assert!(md.contains(explained), "the report lacks {explained}");
    }
    let last = &times[2];
    let n: Vec<u64> = last["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["particles"].as_u64().unwrap())
        .collect();
    assert!(n[0] < n[1] && n[1] < n[2], "ordered by N: {n:?}");
    for q in last["verdicts"].as_array().unwrap() {
        let name = q["quantity"].as_str().unwrap();
        assert_eq!(q["values"].as_array().unwrap().len(), 3, "{name}");
        assert!(q["resolution_floor"].as_f64().unwrap() >= 0.0, "{name}");
        // Three runs: an order, or the reason there is none.
        assert!(
            q["richardson"].is_object() != q["no_order"].is_string(),
            "{name}: {q}"
        );
        let verdict = q["verdict"].as_str().unwrap();
        assert!(
            [
                "converged",
                "not_converged",
                "at_resolution_limit",
                "too_few_particles"
            ]
            .contains(&verdict),
            "{name}: {verdict}"
        );
    }
    // `gi analyze disc RUN_DIR`: one row per snapshot in time order, and the figure.
    let png = dir.path().join("timeline.png");
    let rows = gi_json(&[
        "analyze",
        "disc",
        runs[0].to_str().unwrap(),
        "--json",
        "--plot",
        png.to_str().unwrap(),
    ]);
    let t: Vec<f64> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["time_s"].as_f64().unwrap())
        .collect();
    assert_eq!(
        t,
        [0.0, 900.0, 1800.0],
        "one row per snapshot, in time order"
    );
    // gi's snapshots carry temperatures: every row with a disc has its mean temperature.
    for r in rows.as_array().unwrap() {
        let has_disc = r["disc_mass_kg"].as_f64().unwrap() > 0.0;
        let t = r["disc_mean_temperature_k"].as_f64();
        assert_eq!(t.is_some(), has_disc, "{r}");
        assert!(t.is_none_or(|t| t > 100.0), "{r}");
    }
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // `gi analyze bound RUN_DIR`: the second remnant's orbit in every row. At t = 0 the
    // impactor is on its way in, on an orbit that hits the target.
    let bound = gi_json(&["analyze", "bound", runs[0].to_str().unwrap(), "--json"]);
    let first = &bound[0]["mutual_orbit"];
    assert!(first["closing"].as_bool().unwrap(), "{first}");
    assert!(
        first["periapsis_m"].as_f64().unwrap() < first["contact_distance_m"].as_f64().unwrap(),
        "{first}"
    );
    // The remnant is most of the mass at every resolution: its floor is a few particles.
    let remnant = &last["verdicts"][0];
    let floor = remnant["resolution_floor"].as_f64().unwrap();
    let mass = remnant["values"][1].as_f64().unwrap();
    assert!(
        floor > 0.0 && floor < 3e-3 * mass,
        "floor {floor} of {mass}"
    );
}

#[test]
fn a_run_that_cannot_write_stops_clearly_and_keeps_its_last_snapshot_and_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let run = half_run(dir.path());
    let run_s = run.to_str().unwrap();
    let size = |name: &str| std::fs::metadata(run.join(name)).unwrap().len();
    let (snapshot, checkpoint) = (size("snap_0001.h5"), size("checkpoint.h5"));
    assert!(
        checkpoint > snapshot,
        "a checkpoint holds more than a snapshot"
    );
    // A file-size limit between the two: the next snapshot fits, its checkpoint does not.
    let limit_kib = (snapshot + checkpoint) / 2 / 1024;
    let o = Command::new("bash")
        .args([
            "-c",
            &format!("ulimit -f {limit_kib} && exec \"$0\" sim --restart \"$1\"",),
            env!("CARGO_BIN_EXE_gi"),
            run_s,
        ])
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "a clear error, not a signal: {err}"
    );
    assert!(
        err.contains("run stopped at t = 6.000000e2 s")
            && err.contains("snap_0002.h5")
            && err.contains("checkpoint.h5 holds the last checkpoint (t = 3.000000e2 s)"),
        "{err}"
    );
    // The last checkpoint is intact and no partial file is left behind.
    let kept = std::fs::read_dir(&run)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect::<Vec<_>>();
    assert!(!kept.iter().any(|n| n.ends_with(".tmp")), "{kept:?}");
    assert_eq!(size("checkpoint.h5"), checkpoint);
    // Without the limit the run continues from it to the end.
    let out = gi_stdout(&["sim", "--restart", run_s]);
    assert!(out.contains("done: t = 600.0 s"), "{out}");
}

#[test]
fn planet_balances_its_shells_under_the_density_the_run_will_use() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ic.h5");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "planet",
            "--layer",
            "iron:0.3",
            "--layer",
            "granite:0.7",
            "--mass",
            "1.0",
            "--particles",
            "3000",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        gi(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let o = run(&["--balance-forces", "--density", "evolved"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("balanced on the net radial force"),
        "{}",
        stdout(&o)
    );
    // The density names whose forces are balanced: without the balancing it means nothing.
    let o = run(&["--density", "evolved"]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(stderr(&o).contains("--balance-forces"), "{}", stderr(&o));
}

/// A gi built without MPI, started by a launcher among several processes, refuses to run
/// (each process would run the whole scene and write the same files).
#[cfg(not(feature = "mpi"))]
#[test]
fn sim_refuses_several_mpi_processes_without_the_mpi_build() {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gi"))
        .args(["sim", "--out"])
        .arg(tmp.path().join("run"))
        .env("OMPI_COMM_WORLD_SIZE", "2")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("started 2 processes") && err.contains("--features mpi"),
        "{err}"
    );
    assert!(
        !tmp.path().join("run").exists(),
        "it wrote {}",
        tmp.path().display()
    );
}

/// `gi sim` of the scene `text` (written to `planet.toml` in `tmp`) into `tmp/run`, started
/// in the background, quiet; returns the child and the run directory.
fn spawn_sim(tmp: &Path, text: &str) -> (std::process::Child, std::path::PathBuf) {
    let scene = tmp.join("planet.toml");
    std::fs::write(&scene, text).unwrap();
    let out = tmp.join("run");
    let child = Command::new(env!("CARGO_BIN_EXE_gi"))
        .args([
            "sim",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    (child, out)
}

/// SIGTERM while the bodies are being built and settled stops `gi sim` at once, with the
/// interrupt's exit status: there is no step to finish, and the settling (here thousands of
/// iterations) would otherwise run on to its end before the request was heard.
#[test]
fn sim_stopped_by_sigterm_during_set_up_stops_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let (mut child, out) = spawn_sim(
        tmp.path(),
        "[run]\nend_time_s = 100.0\n[[body]]\nname = \"planet\"\nmass_earth = 0.1\nparticles = 1000\nsettle_iterations = 100000\nlayers = [{ material = \"granite\", mass_fraction = 1.0 }]\n",
    );
    // The output directory is made just before the bodies are built.
    stopped::wait_for(&out);
    std::thread::sleep(std::time::Duration::from_millis(500));
    stopped::send(child.id() as i32, libc::SIGTERM);
    let asked = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if asked.elapsed().as_secs() > 30 {
            child.kill().unwrap();
            panic!("gi sim was still setting up 30 s after SIGTERM");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(130), "{status}");
    assert!(!gi_analysis::run_dir::RunDir::new(&out)
        .checkpoint()
        .exists());
}

/// SIGTERM (a batch system's time limit, `kill PID`) stops `gi sim` as Ctrl-C does: after the
/// step it is in, with a checkpoint there and exit status 130.
#[test]
fn sim_stopped_by_sigterm_writes_a_checkpoint_where_it_stopped() {
    let tmp = tempfile::tempdir().unwrap();
    let (mut child, out) = spawn_sim(
        tmp.path(),
        "[run]\nend_time_s = 1e5\nsnapshot_interval_s = 100.0\ntime_steps = \"block\"\n[[body]]\nname = \"planet\"\nmass_earth = 0.1\nparticles = 1000\nlayers = [{ material = \"granite\", mass_fraction = 1.0 }]\n",
    );
    let run_dir = gi_analysis::run_dir::RunDir::new(&out);
    stopped::wait_for(&run_dir.snapshot(1));
    stopped::send(child.id() as i32, libc::SIGTERM);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status}");
    stopped::stopped_with_checkpoint_s(&out, 1e5);
}
