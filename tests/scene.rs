//! Scenes: defaults are filled and round-trip, physics follows the scene, and bad scenes are
//! refused with the file, line and key.

use gi::physics::{EnergyScheme, Gravity};
use gi::scene::{LoadedScene, SceneError, BUILTIN_SCENE};
use gi::sph::surface::SurfaceEstimator;

const SMALL: &str = r#"
name = "t"

[run]
end_time_s = 100.0
snapshot_interval_s = 50.0

[physics]
gravity = "direct"
energy = "isph"

[[body]]
name = "planet"
mass_earth = 0.1
particles = 500
layers = [{ material = "granite", mass_fraction = 1.0 }]
"#;

fn load(text: &str) -> Result<LoadedScene, SceneError> {
    LoadedScene::from_str(text, "test.toml", ".".into())
}

fn err(text: &str) -> String {
    load(text)
        .expect_err("the scene should be refused")
        .to_string()
}

#[test]
fn resolved_scene_fills_defaults_and_reads_back_the_same() {
    let s = load(SMALL).unwrap();
    let resolved = s.resolved_toml();
    for key in [
        "max_rungs",
        "opening_angle",
        "neighbours",
        "courant",
        "surface_pressure_pa",
        "surface_estimator",
        "balance_forces",
    ] {
        assert!(
            resolved.contains(key),
            "resolved scene lacks {key}:\n{resolved}"
        );
    }
    let again = load(&resolved).unwrap();
    assert_eq!(again.scene, s.scene);
    let ph = s.scene.physics;
    assert_eq!(ph.gravity, Gravity::Direct);
    assert_eq!(ph.energy, EnergyScheme::Isph);
    assert_eq!(ph.surface_estimator, SurfaceEstimator::Paper);
}

#[test]
fn surface_estimator_is_chosen_by_the_scene() {
    let text = SMALL.replace(
        "energy = \"isph\"",
        "energy = \"isph\"\nsurface_estimator = \"linear\"",
    );
    assert_eq!(
        load(&text).unwrap().scene.physics.surface_estimator,
        SurfaceEstimator::Linear
    );
    let e = err(&SMALL.replace(
        "energy = \"isph\"",
        "energy = \"isph\"\nsurface_estimator = \"quadratic\"",
    ));
    assert!(e.contains("line 11") && e.contains("quadratic"), "{e}");
}

#[test]
fn balance_forces_is_a_ballic_body_key() {
    let balanced = SMALL.replace("particles = 500", "particles = 500\nbalance_forces = true");
    assert!(load(&balanced).unwrap().scene.bodies[0].balance_forces);
    let e = err(&SMALL.replace(
        "particles = 500",
        "particles = 500\nmethod = \"lattice\"\nbalance_forces = true",
    ));
    assert!(
        e.contains("balance_forces") && e.contains("Lattice") && e.contains("planet"),
        "{e}"
    );
}

#[test]
fn centre_is_a_ballic_body_key() {
    let lattice = SMALL.replace("particles = 500", "particles = 500\ncentre = \"lattice\"");
    assert_eq!(
        load(&lattice).unwrap().scene.bodies[0].centre,
        Some(gi::ic::Centre::Lattice)
    );
    assert_eq!(load(SMALL).unwrap().scene.bodies[0].centre, None);
    let e = err(&SMALL.replace(
        "particles = 500",
        "particles = 500\nmethod = \"random_shells\"\ncentre = \"lattice\"",
    ));
    assert!(e.contains("centre") && e.contains("RandomShells"), "{e}");
    let e = err(&SMALL.replace("particles = 500", "particles = 500\ncentre = \"cube\""));
    assert!(e.contains("cube"), "{e}");
    let e = err(&file_body("centre = \"lattice\""));
    assert!(e.contains("centre") && e.contains("from a file"), "{e}");
}

#[test]
fn relax_s_is_a_positive_duration_of_a_planet_body() {
    let relaxed = SMALL.replace("particles = 500", "particles = 500\nrelax_s = 300.0");
    assert_eq!(load(&relaxed).unwrap().scene.bodies[0].relax_s, Some(300.0));
    for bad in ["0.0", "-5.0", "nan"] {
        let e = err(&SMALL.replace(
            "particles = 500",
            &format!("particles = 500\nrelax_s = {bad}"),
        ));
        assert!(e.contains("relax_s") && e.contains("> 0"), "{bad}: {e}");
    }
    assert!(
        load(&file_body("")).is_ok(),
        "a file body is read at set-up"
    );
    let e = err(&file_body("relax_s = 300.0"));
    assert!(e.contains("relax_s") && e.contains("from a file"), "{e}");
}

/// SMALL with its planet read from a file instead, and `extra` (a key line) in its body.
fn file_body(extra: &str) -> String {
    let planet_keys =
        "mass_earth = 0.1\nparticles = 500\nlayers = [{ material = \"granite\", mass_fraction = 1.0 }]";
    SMALL.replace(planet_keys, &format!("file = \"ic.h5\"\n{extra}"))
}

#[test]
fn settle_iterations_is_a_positive_count_of_a_planet_body() {
    let settled = SMALL.replace("particles = 500", "particles = 500\nsettle_iterations = 8");
    assert_eq!(
        load(&settled).unwrap().scene.bodies[0].settle_iterations,
        Some(8)
    );
    let e = err(&SMALL.replace("particles = 500", "particles = 500\nsettle_iterations = 0"));
    assert!(e.contains("settle_iterations") && e.contains("≥ 1"), "{e}");
    let e = err(&SMALL.replace("particles = 500", "particles = 500\nsettle_iterations = -3"));
    assert!(e.contains("settle_iterations"), "{e}");
    let e = err(&file_body("settle_iterations = 8"));
    assert!(
        e.contains("settle_iterations") && e.contains("from a file"),
        "{e}"
    );
}

#[test]
fn builtin_scene_is_valid() {
    let s = load(BUILTIN_SCENE).unwrap();
    assert_eq!(s.scene.bodies.len(), 2);
    assert!(s.scene.impact.is_some());
}

#[test]
fn unknown_key_names_line_and_key() {
    let text = SMALL.replace(
        "energy = \"isph\"",
        "energy = \"isph\"\nopening_angel = 0.5",
    );
    let e = err(&text);
    assert!(e.contains("test.toml"), "{e}");
    assert!(e.contains("opening_angel"), "{e}");
    assert!(e.contains("line 11"), "{e}");
}

#[test]
fn wrong_unit_key_is_unknown() {
    // Times are in seconds: a key in hours does not exist.
    let text = SMALL.replace("end_time_s = 100.0", "end_time_h = 100.0");
    let e = err(&text);
    assert!(e.contains("end_time_h") && e.contains("line 5"), "{e}");
}

#[test]
fn wrong_type_names_line() {
    let text = SMALL.replace("mass_earth = 0.1", "mass_earth = \"0.1 Earth\"");
    let e = err(&text);
    assert!(e.contains("line 14") && e.contains("mass_earth"), "{e}");
}

#[test]
fn impossible_values_name_line_and_key() {
    let cases = [
        (
            "mass_earth = 0.1",
            "mass_earth = -0.1",
            "body.mass_earth",
            14,
        ),
        (
            "end_time_s = 100.0",
            "end_time_s = 0.0",
            "run.end_time_s",
            5,
        ),
        (
            "gravity = \"direct\"",
            "gravity = \"direct\"\nneighbours = 3",
            "physics.neighbours",
            10,
        ),
        (
            "gravity = \"direct\"",
            "gravity = \"direct\"\ncourant_approach_weight = -3.0",
            "physics.courant_approach_weight",
            10,
        ),
        // The error-controlled opening criterion is the tree's, and a positive error.
        (
            "gravity = \"direct\"",
            "gravity = \"direct\"\ngravity_tolerance = 1e-3",
            "physics.gravity_tolerance",
            10,
        ),
        (
            "gravity = \"direct\"",
            "gravity = \"tree\"\ngravity_tolerance = 0.0",
            "physics.gravity_tolerance",
            10,
        ),
        // Closing ISPH's steps on the work needs a force whose work the isentropes take.
        (
            "energy = \"isph\"",
            "energy = \"isph\"\nisph_relabel = \"work\"",
            "physics.isph_relabel",
            11,
        ),
        // ISPH cannot go below the cold curve; the energy floor is classic SPH's.
        (
            "energy = \"isph\"",
            "energy = \"isph\"\nenergy_floor = \"zero\"",
            "physics.energy_floor",
            11,
        ),
        (
            "mass_fraction = 1.0",
            "mass_fraction = 0.7",
            "body.layers",
            16,
        ),
        (
            "material = \"granite\"",
            "material = \"unobtainium\"",
            "unobtainium",
            0,
        ),
    ];
    for (from, to, key, line) in cases {
        let text = SMALL.replace(from, to);
        match load(&text) {
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains(key), "{to}: {e}");
                if line > 0 {
                    assert!(e.contains(&format!("line {line}")), "{to}: {e}");
                }
            }
            // An unknown material is found when the bodies are built.
            Ok(s) => {
                let e = gi::scene::bodies::build(&s).unwrap_err();
                let e = format!("{e:#}");
                assert!(e.contains("unobtainium") && e.contains("planet"), "{e}");
            }
        }
    }
}

#[test]
fn impact_errors_name_the_key() {
    let with_impact = format!(
        "{SMALL}\n[[body]]\nname = \"imp\"\nmass_earth = 0.01\nparticles = 100\nlayers = [{{ material = \"granite\", mass_fraction = 1.0 }}]\n\n[impact]\ntarget = \"planet\"\nimpactor = \"moon\"\nimpact_parameter = 0.5\ncontact_speed_m_s = 9000.0\ntime_before_contact_s = 600.0\n"
    );
    let e = err(&with_impact);
    assert!(
        e.contains("impact.impactor") && e.contains("moon") && e.contains("imp"),
        "{e}"
    );
    let both = with_impact.replace("\"moon\"", "\"imp\"").replace(
        "time_before_contact_s = 600.0",
        "time_before_contact_s = 600.0\ninitial_separation_m = 2e7",
    );
    assert!(err(&both).contains("not both"));
    let b = with_impact
        .replace("\"moon\"", "\"imp\"")
        .replace("impact_parameter = 0.5", "impact_parameter = 1.5");
    assert!(err(&b).contains("impact.impact_parameter"));
    let ok = with_impact.replace("\"moon\"", "\"imp\"");
    assert!(load(&ok).is_ok());
}

#[test]
fn every_example_scene_reads() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut n = 0;
    for dir in std::fs::read_dir(&root).unwrap() {
        let dir = dir.unwrap().path();
        if !dir.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&dir).unwrap() {
            let f = f.unwrap().path();
            if f.extension().is_some_and(|e| e == "toml") {
                LoadedScene::from_file(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                n += 1;
            }
        }
    }
    assert!(n >= 6, "found {n} example scenes");
}

#[test]
fn match_density_is_a_planet_body_key() {
    let matched = SMALL.replace("particles = 500", "particles = 500\nmatch_density = true");
    assert!(load(&matched).unwrap().scene.bodies[0].match_density);
    let random = SMALL.replace(
        "particles = 500",
        "particles = 500\nmethod = \"random_shells\"\nmatch_density = true",
    );
    assert!(load(&random).is_ok(), "any placement method may be matched");
    let e = err(&SMALL.replace(
        "particles = 500",
        "particles = 500\nbalance_forces = true\nmatch_density = true",
    ));
    assert!(
        e.contains("match_density") && e.contains("balance_forces"),
        "{e}"
    );
}

/// A scene whose one body is the 200-particle SWIFT fixture (material IDs 100 and 101).
fn swift_fixture_scene(extra: &str) -> String {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/swift_impact_n200.hdf5");
    format!(
        "name = \"t\"\n[run]\nend_time_s = 1.0\nsnapshot_interval_s = 1.0\n[[body]]\nname = \"swift\"\nfile = \"{}\"\n{extra}\n",
        file.display()
    )
}

#[test]
fn a_file_bodys_material_ids_can_be_read_as_other_materials() {
    let ids = |text: &str| {
        let init = gi::scene::bodies::build(&load(text).unwrap()).unwrap();
        let count = |id| {
            init.particles
                .material_ids
                .iter()
                .filter(|&&m| m == id)
                .count()
        };
        (count(100), count(101), count(150), count(151))
    };
    let (fe, granite, _, _) = ids(&swift_fixture_scene(""));
    assert!(
        fe > 0 && granite > 0,
        "the fixture holds both SWIFT materials"
    );
    let remapped = ids(&swift_fixture_scene(
        "read_ids_as = { 100 = \"iron\", 101 = \"granite\" }",
    ));
    assert_eq!(remapped, (0, 0, fe, granite));
    let absent = swift_fixture_scene("read_ids_as = { 104 = \"ice\" }");
    let e = gi::scene::bodies::build(&load(&absent).unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("104") && e.contains("swift_impact_n200"), "{e}");
    let e = err(&swift_fixture_scene("read_ids_as = { iron = \"iron\" }"));
    assert!(
        e.contains("body.read_ids_as") && e.contains("'iron'"),
        "{e}"
    );
    let e = err(&SMALL.replace(
        "particles = 500",
        "particles = 500\nread_ids_as = { 100 = \"iron\" }",
    ));
    assert!(
        e.contains("read_ids_as") && e.contains("from a file"),
        "{e}"
    );
}

/// A run under way may change its `[run]` and `[physics]` values (`gi sim --restart --set`),
/// not its bodies or impact, whose particles exist already; the changed scene is checked as a
/// file is.
#[test]
fn only_run_and_physics_values_change_in_a_run_under_way() {
    let builtin = load(gi::scene::BUILTIN_SCENE).unwrap();
    let set = |k: &str, v: &str| vec![(k.to_string(), v.to_string())];
    let e = builtin
        .with_values(&set("impact.impact_parameter", "0.5"), "changed")
        .unwrap_err()
        .to_string();
    assert!(e.contains("only a [run] or [physics] value"), "{e}");
    let e = format!(
        "{:#}",
        builtin
            .with_values(&set("physics.neighbours", "3"), "changed")
            .unwrap_err()
    );
    assert!(e.contains("physics.neighbours"), "{e}");
    let changed = builtin
        .with_values(&set("opening_angle", "0.5"), "changed")
        .unwrap();
    assert_eq!(changed.scene.physics.opening_angle, 0.5);
    assert_eq!(changed.scene.bodies.len(), builtin.scene.bodies.len());
}
