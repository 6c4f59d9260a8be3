//! Log–log point plots skip what log axes cannot show instead of failing or running away.

use gi_analysis::plot::series::{draw_points, Series};

#[test]
fn points_with_zero_or_infinite_values_are_left_out() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("pareto.png");
    let series = vec![
        Series {
            label: "finite".into(),
            points: vec![(2.0, 1e-3), (8.0, 3e-4)],
        },
        Series {
            label: "degenerate".into(),
            points: vec![(4.0, f64::INFINITY), (5.0, 0.0), (f64::NAN, 1e-3)],
        },
    ];
    draw_points(
        &png,
        "error against wall time",
        "wall (s)",
        "error",
        &series,
    )
    .unwrap();
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    // Nothing drawable is an error, not an empty figure.
    let none = vec![Series {
        label: "degenerate".into(),
        points: vec![(4.0, f64::INFINITY)],
    }];
    assert!(draw_points(&png, "t", "x", "y", &none).is_err());
}
