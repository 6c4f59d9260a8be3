//! rerun recordings: a saved .rrd holds the particle frames and the conserved-quantity
//! series that were logged, on their timelines.

mod common;

use gi_analysis::recording::{contents, Colouring, Conserved, Recorder, PARTICLES};

#[test]
fn saved_recording_holds_frames_and_series() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("run.rrd");
    let snap = common::sample_snapshot(500);
    {
        let rec = Recorder::save("gi-test", &path).unwrap();
        for frame in 0..3 {
            let colouring = if frame == 1 {
                Colouring::Material
            } else {
                Colouring::Density
            };
            rec.log_particles(frame, 600.0 * frame as f64, &snap.particles, colouring)
                .unwrap();
        }
        for step in 0..7 {
            let c = Conserved {
                kinetic_j: 1e30 + step as f64,
                internal_j: 2e30,
                potential_j: -5e30,
                angular_momentum_z_kg_m2_s: 3e34,
            };
            rec.log_conserved(step, 10.0 * step as f64, c).unwrap();
        }
        rec.flush().unwrap();
    }
    let c = contents(&path).unwrap();
    assert_eq!(c.rows.get(PARTICLES), Some(&3), "{:?}", c.rows);
    for series in [
        "energy/kinetic",
        "energy/internal",
        "energy/potential",
        "energy/total",
        "momentum/angular_z",
    ] {
        assert_eq!(c.rows.get(series), Some(&7), "{series}: {:?}", c.rows);
    }
    for t in ["frame", "sim_time", "step"] {
        assert!(
            c.timelines.contains(t),
            "timeline {t} missing: {:?}",
            c.timelines
        );
    }
    assert!(contents(&tmp.path().join("absent.rrd")).is_err());
}
