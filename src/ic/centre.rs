//! How a BALLIC planet's centre is filled (`centre = "shells" | "lattice"`, `gi planet
//! --centre`).
//!
//! HEALPix shells cannot tile the innermost few hundred particles: a shell of 12, 48 or 192
//! particles is too coarse to be a sphere. Left as shells, the centre of a planet settles into
//! shells well off the model's density, an arrangement that then falls in within minutes,
//! settled or not (`examples/equilibrium/README.md`). A face-centred cubic ball, the densest
//! packing, has no such shells: its sites are alike, so it holds under pressure.
//! [`Centre::Lattice`] puts one in place of those shells, with as many particles.

use super::{random_rotation, Shell};
use gi_analysis::profile::{ProfileState, RadialProfile};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// How the centre inside the finer shells is filled.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Centre {
    /// HEALPix shells down to 12-particle ones (the paper's BALLIC).
    #[default]
    Shells,
    /// The innermost shells of at most [`LATTICE_CENTRE_MAX_SHELL`] particles each, of the
    /// innermost layer's material and together at most [`LATTICE_CENTRE_MAX_FRACTION`] of the
    /// planet's particles, replaced by as many sites of a face-centred cubic lattice (a site
    /// at the centre, randomly rotated) at those shells' mean density.
    Lattice,
}

/// What a lattice centre replaced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeCentre {
    /// Particles in the ball (those of the shells it replaced).
    pub particles: usize,
    /// The lattice's cube side (m); neighbours sit 1/√2 of it apart.
    pub cube_side_m: f64,
}

/// The largest shell (particles) a lattice centre replaces: n_side ≤ 4.
pub const LATTICE_CENTRE_MAX_SHELL: usize = 192;
/// The largest share of a planet's particles a lattice centre takes: its density is uniform,
/// so in a small planet, whose shells are all coarse, it would flatten the profile (the
/// centre is 0.4 % of a 1e5 Earth's particles and 4.8 % of a 1e4 one's).
pub const LATTICE_CENTRE_MAX_FRACTION: f64 = 0.1;

/// The four sites of an fcc cube of unit side.
const FCC_BASIS: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.5, 0.0, 0.5],
    [0.0, 0.5, 0.5],
];

/// Replaces the particles of the centre's shells (the last entries of `x` and `s`, which hold
/// `shells` in order, outermost first) by an fcc ball of as many sites, each given the
/// profile's state at its radius in its shell's material. `None` where no shell qualifies.
pub(super) fn fill_with_lattice(
    profile: &RadialProfile,
    shells: &[Shell],
    seed: u64,
    x: &mut [[f64; 3]],
    s: &mut [(ProfileState, i32)],
) -> Option<LatticeCentre> {
    let material = shells.last()?.material_id;
    let most = (LATTICE_CENTRE_MAX_FRACTION * x.len() as f64) as usize;
    let (mut n, mut edge_m) = (0, None);
    for shell in shells.iter().rev() {
        let coarse = shell.count() <= LATTICE_CENTRE_MAX_SHELL && shell.material_id == material;
        if !coarse || n + shell.count() > most {
            break;
        }
        n += shell.count();
        edge_m = Some(shell.r_out_m);
    }
    let (sites, cube_side_m) = fcc_ball(n, edge_m?);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // A stream of its own: the shells' rotations use streams 0, 1, 2, … by shell.
    rng.set_stream(u64::MAX);
    let rotation = random_rotation(&mut rng);
    let start = x.len() - n;
    for (i, site) in sites.iter().enumerate() {
        let p = rotation * site;
        x[start + i] = p.into();
        s[start + i] = (profile.state_in_layer(p.norm(), material), material);
    }
    Some(LatticeCentre {
        particles: n,
        cube_side_m,
    })
}

/// The `n` sites nearest a site of the fcc lattice whose number density puts `n` sites in a
/// ball of radius `radius` (m), that site at the origin; with the lattice's cube side (m).
fn fcc_ball(n: usize, radius: f64) -> (Vec<Vector3<f64>>, f64) {
    let volume = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    let side = (FCC_BASIS.len() as f64 * volume / n as f64).cbrt();
    // Cubes out to two sides beyond the ball hold its n nearest sites with room to spare.
    let k = (radius / side).ceil() as i64 + 2;
    let mut sites = Vec::with_capacity(FCC_BASIS.len() * (2 * k as usize + 1).pow(3));
    for i in -k..=k {
        for j in -k..=k {
            for l in -k..=k {
                for b in &FCC_BASIS {
                    let cell = Vector3::new(i as f64 + b[0], j as f64 + b[1], l as f64 + b[2]);
                    sites.push(cell * side);
                }
            }
        }
    }
    sites.sort_by(|p, q| p.norm_squared().total_cmp(&q.norm_squared()));
    sites.truncate(n);
    (sites, side)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_fcc_ball_holds_its_sites_at_the_density_asked_for() {
        let (n, radius) = (252, 1.0e6);
        let (sites, side) = fcc_ball(n, radius);
        assert_eq!(sites.len(), n);
        assert_eq!(sites[0].norm(), 0.0, "a site at the centre");
        // Four sites a cube: the side holds n sites in the ball's volume.
        let volume = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        assert!((4.0 * volume / side.powi(3) / n as f64 - 1.0).abs() < 1e-12);
        // The nearest-neighbour distance of fcc is side/√2, and twelve sites sit there.
        let nearest = side / 2f64.sqrt();
        let first_shell = sites[1..]
            .iter()
            .filter(|p| (p.norm() - nearest).abs() < 1e-9 * radius)
            .count();
        assert_eq!(first_shell, 12);
        // The ball's edge lies at the radius asked for, to within one neighbour distance.
        let edge = sites.last().unwrap().norm();
        assert!(
            (edge - radius).abs() < nearest,
            "edge {edge} m against {radius} m"
        );
        // Its centre of mass is near the origin (a cut shell of equal-distance sites leaves
        // the ball a little lopsided).
        let com: Vector3<f64> = sites.iter().sum::<Vector3<f64>>() / n as f64;
        assert!(com.norm() < 0.1 * nearest, "centre of mass {com:?}");
    }
}
