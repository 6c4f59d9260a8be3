//! Friends-of-friends clumps: particles i and j are friends when their distance is below
//! `linking` × min(H_i, H_j) (H the kernel support radius, so a clump is material in SPH
//! contact; the smaller of the two so that a sparse particle with a large H does not reach
//! into a dense body it merely flies past), and a clump is a connected set of friends. The planet and the impactor remnant
//! of an impact are the two most massive clumps.
//!
//! Neighbours come from cell grids, one per class of linking length (this crate must not use
//! the simulator's octree; see [`friends_of_friends`] for why not a k-d tree); the
//! union–find is ours, a dozen lines.

use ahash::AHashMap;
use rayon::prelude::*;

/// Particles whose friends are found before they are joined.
const FOF_CHUNK: usize = 4096;

/// Default linking factor on the support radius: half of H, i.e. the particle's h.
pub const DEFAULT_LINKING: f64 = 0.5;

/// Clumps of a particle set, most massive first.
#[derive(Debug, Clone, PartialEq)]
pub struct Clumps {
    /// Clump index of each particle (0 = most massive).
    pub of_particle: Vec<usize>,
    /// Mass of each clump (kg), descending.
    pub masses_kg: Vec<f64>,
}

impl Clumps {
    /// Indices of the particles of clump `k`.
    pub fn members(&self, k: usize) -> Vec<usize> {
        (0..self.of_particle.len())
            .filter(|&i| self.of_particle[i] == k)
            .collect()
    }

    /// The clumps of at least `min_particles` particles, each as (clump index, its
    /// particles), most massive first, in one pass. Most of a snapshot's clumps are single
    /// particles: they get no list.
    pub fn members_of_clumps_of_at_least(&self, min_particles: usize) -> Vec<(usize, Vec<usize>)> {
        let mut count = vec![0usize; self.masses_kg.len()];
        for &k in &self.of_particle {
            count[k] += 1;
        }
        let mut slot = vec![usize::MAX; count.len()];
        let mut groups = Vec::new();
        for k in (0..count.len()).filter(|&k| count[k] >= min_particles) {
            slot[k] = groups.len();
            groups.push((k, Vec::with_capacity(count[k])));
        }
        for (i, &k) in self.of_particle.iter().enumerate() {
            if let Some((_, g)) = groups.get_mut(slot[k]) {
                g.push(i);
            }
        }
        groups
    }

    /// The particles of every clump, most massive first, in one pass.
    pub fn all_members(&self) -> Vec<Vec<usize>> {
        let mut groups = vec![Vec::new(); self.masses_kg.len()];
        for (i, &k) in self.of_particle.iter().enumerate() {
            groups[k].push(i);
        }
        groups
    }
}

/// Friends-of-friends clumps among the particles `members` of `p` alone (indices into `p`),
/// most massive first. Two bodies that a bridge of other particles joined into one clump
/// (an impact's arm between the planet and the impactor remnant) come apart here once the
/// bridge's particles are left out of `members`.
pub fn clumps_among(
    p: &crate::snapshot::Particles,
    members: &[usize],
    linking: f64,
) -> Vec<Vec<usize>> {
    let pick = |field: &[f64]| members.iter().map(|&i| field[i]).collect::<Vec<f64>>();
    let positions: Vec<[f64; 3]> = members.iter().map(|&i| p.positions_m[i]).collect();
    friends_of_friends(
        &positions,
        &pick(&p.smoothing_lengths_m),
        &pick(&p.masses_kg),
        linking,
    )
    .all_members()
    .into_iter()
    .map(|g| g.into_iter().map(|j| members[j]).collect())
    .collect()
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// The particles of one linking-length class (ℓ = linking × H within a factor 2) in a cell
/// grid whose cells are as wide as the class's largest ℓ: a dense array of cells over the
/// class's bounding box where that box holds few enough cells, a hash map of the occupied
/// cells where it does not (a class spread thinly over a large volume).
struct ClassGrid {
    cell_m: f64,
    /// Global particle indices, grouped by cell (u32: 2³² particles would need half a
    /// terabyte of memory before they reached here).
    order: Vec<u32>,
    cells: Cells,
}

enum Cells {
    /// The box's lowest cell, its size in cells, and where each cell (x fastest) starts in
    /// `order`, with one entry past the last.
    Dense {
        lowest: [i64; 3],
        size: [i64; 3],
        starts: Vec<u32>,
    },
    /// Each occupied cell's range in `order`.
    Sparse(AHashMap<[i64; 3], (usize, usize)>),
}

/// Most cells per particle a dense grid may hold.
const DENSE_CELLS_PER_PARTICLE: i64 = 4;

impl ClassGrid {
    fn cell_of(&self, x: [f64; 3]) -> [i64; 3] {
        cell_of(x, self.cell_m)
    }

    fn new(members: Vec<usize>, positions_m: &[[f64; 3]], cell_m: f64) -> Self {
        let key = |i: usize| cell_of(positions_m[i], cell_m);
        let (mut lowest, mut highest) = ([i64::MAX; 3], [i64::MIN; 3]);
        for &i in &members {
            let k = key(i);
            for a in 0..3 {
                lowest[a] = lowest[a].min(k[a]);
                highest[a] = highest[a].max(k[a]);
            }
        }
        let size = [0, 1, 2].map(|a| highest[a].saturating_sub(lowest[a]).saturating_add(1));
        let volume = size.iter().try_fold(1i64, |v, &s| v.checked_mul(s));
        let limit = DENSE_CELLS_PER_PARTICLE.saturating_mul(members.len() as i64) + 64;
        if let Some(cells) = volume.filter(|&v| v > 0 && v <= limit && v < u32::MAX as i64) {
            // Each member as its cell's linear index (x fastest) and its index, packed in one
            // u64 to sort (both fit in 32 bits: cells and particles number under 2³²).
            let linear = |k: [i64; 3]| {
                ((k[2] - lowest[2]) * size[1] + (k[1] - lowest[1])) * size[0] + (k[0] - lowest[0])
            };
            let mut packed: Vec<u64> = members
                .par_iter()
                .map(|&i| ((linear(key(i)) as u64) << 32) | i as u64)
                .collect();
            packed.par_sort_unstable();
            let mut starts = vec![0u32; cells as usize + 1];
            for &p in &packed {
                starts[(p >> 32) as usize + 1] += 1;
            }
            for c in 0..cells as usize {
                starts[c + 1] += starts[c];
            }
            return ClassGrid {
                cell_m,
                order: packed.into_iter().map(|p| p as u32).collect(),
                cells: Cells::Dense {
                    lowest,
                    size,
                    starts,
                },
            };
        }
        let mut keyed: Vec<([i64; 3], u32)> =
            members.into_iter().map(|i| (key(i), i as u32)).collect();
        keyed.par_sort_unstable();
        let mut map = AHashMap::default();
        let mut start = 0;
        for k in 1..=keyed.len() {
            if k == keyed.len() || keyed[k].0 != keyed[start].0 {
                map.insert(keyed[start].0, (start, k));
                start = k;
            }
        }
        ClassGrid {
            cell_m,
            order: keyed.into_iter().map(|(_, i)| i).collect(),
            cells: Cells::Sparse(map),
        }
    }

    /// Calls `visit` with every particle in the 27 cells about `x` (all those within one
    /// cell width of it).
    fn around(&self, x: [f64; 3], mut visit: impl FnMut(usize)) {
        let c = self.cell_of(x);
        match &self.cells {
            Cells::Dense {
                lowest,
                size,
                starts,
            } => {
                // Saturating: a query point may lie anywhere (a damaged file's huge coordinates).
                let rel = [0, 1, 2].map(|a| c[a].saturating_sub(lowest[a]));
                let (x0, x1) = (
                    rel[0].saturating_sub(1).max(0),
                    rel[0].saturating_add(1).min(size[0] - 1),
                );
                if x0 > x1 {
                    return;
                }
                for z in rel[2].saturating_sub(1).max(0)..=rel[2].saturating_add(1).min(size[2] - 1)
                {
                    for y in
                        rel[1].saturating_sub(1).max(0)..=rel[1].saturating_add(1).min(size[1] - 1)
                    {
                        let row = ((z * size[1] + y) * size[0]) as usize;
                        let (a, b) = (starts[row + x0 as usize], starts[row + x1 as usize + 1]);
                        self.order[a as usize..b as usize]
                            .iter()
                            .for_each(|&j| visit(j as usize));
                    }
                }
            }
            Cells::Sparse(map) => {
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let key = [
                                c[0].saturating_add(dx),
                                c[1].saturating_add(dy),
                                c[2].saturating_add(dz),
                            ];
                            if let Some(&(a, b)) = map.get(&key) {
                                self.order[a..b].iter().for_each(|&j| visit(j as usize));
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The cell of width `cell_m` holding `x`.
fn cell_of(x: [f64; 3], cell_m: f64) -> [i64; 3] {
    x.map(|c| (c / cell_m).floor() as i64)
}

/// The linking-length class of ℓ: ⌊log₂ ℓ⌋ (ℓ > 0 and finite in a valid snapshot; anything
/// else joins the smallest class).
fn class_of(l: f64) -> i32 {
    if l > 0.0 && l.is_finite() {
        l.log2().floor() as i32
    } else {
        i32::MIN
    }
}

/// Friends-of-friends with linking length `linking` × H.
///
/// A pair is friends when d < ℓ_min = linking × min(H_i, H_j), so it is found from the
/// particle with the smaller ℓ, within its own ℓ. The particles are split into classes of ℓ
/// within a factor 2, each in a cell grid as wide as its largest ℓ, and a particle searches
/// the 27 cells about it in the grids of its own class and the larger ones: a sparse
/// particle with a large H never walks the dense body's particles, none of which can be its
/// friend. (A k-d tree query per particle, kiddo's, took 1.7–1.8 s on the 1e6-particle bench
/// planet where the grid takes 1.0–1.1 s, and 0.3 s against 0.1 s at 1e5, on the 2-core
/// machine: these are fixed-radius searches of a few neighbours each, which a grid answers
/// from contiguous rows.)
pub fn friends_of_friends(
    positions_m: &[[f64; 3]],
    support_m: &[f64],
    masses_kg: &[f64],
    linking: f64,
) -> Clumps {
    let n = positions_m.len();
    let ell = |i: usize| linking * support_m[i];
    let mut by_class: std::collections::BTreeMap<i32, Vec<usize>> = Default::default();
    for i in 0..n {
        by_class.entry(class_of(ell(i))).or_default().push(i);
    }
    let class_index: AHashMap<i32, usize> =
        by_class.keys().enumerate().map(|(k, &c)| (c, k)).collect();
    let grids: Vec<ClassGrid> = by_class
        .into_values()
        .map(|members| {
            let widest = members.iter().map(|&i| ell(i)).fold(0.0, f64::max);
            // A class of ℓ ≤ 0 (invalid input) still needs a cell width.
            ClassGrid::new(members, positions_m, widest.max(f64::MIN_POSITIVE))
        })
        .collect();
    // Friends found in parallel a chunk at a time and joined at once, so that memory stays
    // bounded by one chunk's lists.
    let mut parent: Vec<usize> = (0..n).collect();
    for start in (0..n).step_by(FOF_CHUNK) {
        let friends: Vec<(usize, Vec<usize>)> = (start..(start + FOF_CHUNK).min(n))
            .into_par_iter()
            .map(|i| {
                let (l, x) = (ell(i), positions_m[i]);
                let own = class_index[&class_of(l)];
                let mut within = Vec::new();
                for (k, grid) in grids.iter().enumerate().skip(own) {
                    grid.around(x, |j| {
                        // Within the smaller linking length; a pair within one class once,
                        // from its lower index (both find it).
                        let lj = ell(j);
                        let d2 = (0..3)
                            .map(|a| (positions_m[j][a] - x[a]).powi(2))
                            .sum::<f64>();
                        if j != i && d2 < l.min(lj).powi(2) && (k > own || j > i) {
                            within.push(j);
                        }
                    });
                }
                (i, within)
            })
            .collect();
        for (i, fs) in friends {
            for j in fs {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let roots: Vec<usize> = (0..n).map(|i| find(&mut parent, i)).collect();
    let mut mass_of_root = std::collections::HashMap::new();
    for (i, &r) in roots.iter().enumerate() {
        *mass_of_root.entry(r).or_insert(0.0) += masses_kg[i];
    }
    let mut ranked: Vec<(usize, f64)> = mass_of_root.into_iter().collect();
    // Heaviest first; ties by root index, so the order is reproducible.
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let rank: std::collections::HashMap<usize, usize> = ranked
        .iter()
        .enumerate()
        .map(|(k, &(r, _))| (r, k))
        .collect();
    Clumps {
        of_particle: roots.iter().map(|r| rank[r]).collect(),
        masses_kg: ranked.iter().map(|&(_, m)| m).collect(),
    }
}
