//! One spatial tree for neighbour search and gravity: an octree over particles sorted along
//! a Morton (Z-order) curve.
//!
//! Why an octree on a Morton order rather than a k-d tree: the sort gives the space-filling-
//! curve particle order the engine wants anyway (contiguous memory per node, and a domain of
//! a future MPI decomposition is a contiguous key range), every node is a contiguous range of
//! that order, cubic cells make the gravity opening criterion and multipole bookkeeping
//! simple, and the build is a parallel sort followed by splits found by binary search on the
//! keys. Gravity moments are computed only when asked for, so a scene without gravity never
//! builds them. A tree over particles in a periodic box ([`Tree::in_periodic_box`]) looks
//! through the box's faces in its neighbour searches ([`PeriodicBox`]).

mod periodic;

pub use periodic::PeriodicBox;
use rayon::prelude::*;

/// Particles per leaf at most.
pub const LEAF_SIZE: usize = 16;
/// Most active particles in a neighbour-walk group (see [`Tree::active_groups`]).
pub const GROUP_SIZE: usize = 64;
/// Most particles, active or not, in the cell of a substep's walk group (see
/// [`Tree::active_groups`]): eight times [`GROUP_SIZE`], one octree level up.
pub const GROUP_SPAN: usize = 512;
/// The largest ratio of two active particles' search reaches in one walk group (see
/// [`Tree::active_groups`]).
pub const REACH_SPREAD: f64 = 2.0;
/// Bits of the Morton key per axis.
const BITS: u32 = 21;

/// Marks an absent child.
const NONE: u32 = u32::MAX;

/// One cubic cell of the tree.
#[derive(Debug, Clone)]
pub struct Node {
    /// Geometric centre of the cell (m).
    pub centre: [f64; 3],
    /// Half the cell's edge (m).
    pub half: f64,
    /// The node's particles are `order[start..end]`.
    pub start: usize,
    pub end: usize,
    /// Child node indices, `u32::MAX` where a child is empty; all absent in a leaf.
    pub children: [u32; 8],
}

impl Node {
    pub fn is_leaf(&self) -> bool {
        self.children.iter().all(|&c| c == NONE)
    }

    /// Indices of the present children.
    pub fn child_indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.children
            .iter()
            .filter(|&&c| c != NONE)
            .map(|&c| c as usize)
    }
}

/// The octree.
#[derive(Debug, Clone)]
pub struct Tree {
    pub nodes: Vec<Node>,
    /// Particle indices in Morton order.
    pub order: Vec<usize>,
    /// Positions in Morton order (m), for cache-friendly walks.
    pub positions: Vec<[f64; 3]>,
    /// Leaf node indices in Morton order, found once at build for every walk to share.
    leaves: Vec<usize>,
    /// The walk groups of a pass over every particle ([`Tree::groups`]), found once at build.
    groups: Vec<usize>,
    /// Each node's particles' bounding box (lowest and highest corner, m), which the
    /// neighbour walks test ([`Tree::near_box`]).
    bounds: Vec<[[f64; 3]; 2]>,
    /// The periodic box the particles live in, if any ([`periodic`]'s module doc).
    periodic: Option<PeriodicBox>,
}

/// Spreads the low 21 bits of `v` to every third bit.
fn spread_bits(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

fn morton(p: &[f64; 3], lo: &[f64; 3], scale: f64) -> u64 {
    let q = |k: usize| (((p[k] - lo[k]) * scale) as u64).min((1 << BITS) - 1);
    spread_bits(q(0)) | spread_bits(q(1)) << 1 | spread_bits(q(2)) << 2
}

impl Tree {
    /// Builds the tree over `positions` (m). Panics on an empty set (callers have particles).
    pub fn build(positions: &[[f64; 3]]) -> Tree {
        assert!(!positions.is_empty(), "a tree needs particles");
        let (lo, hi) = bounding_box(positions.iter());
        let edge = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max).max(1e-30) * (1.0 + 1e-9);
        let scale = (1u64 << BITS) as f64 / edge;
        let mut keyed: Vec<(u64, usize)> = positions
            .par_iter()
            .enumerate()
            .map(|(i, p)| (morton(p, &lo, scale), i))
            .collect();
        keyed.par_sort_unstable();
        let keys: Vec<u64> = keyed.iter().map(|k| k.0).collect();
        let order: Vec<usize> = keyed.iter().map(|k| k.1).collect();
        let sorted: Vec<[f64; 3]> = order.iter().map(|&i| positions[i]).collect();
        let half = 0.5 * edge;
        let root = Node {
            centre: [lo[0] + half, lo[1] + half, lo[2] + half],
            half,
            start: 0,
            end: positions.len(),
            children: [NONE; 8],
        };
        let mut nodes = vec![root];
        split(&mut nodes, 0, &keys, 3 * BITS);
        let mut leaves: Vec<usize> = (0..nodes.len()).filter(|&n| nodes[n].is_leaf()).collect();
        leaves.sort_by_key(|&n| nodes[n].start);
        let bounds = particle_bounds(&nodes, &sorted);
        let mut tree = Tree {
            nodes,
            order,
            positions: sorted,
            leaves,
            groups: Vec::new(),
            bounds,
            periodic: None,
        };
        tree.groups = tree.active_groups(None, |_| 1.0);
        tree
    }

    /// The same tree over particles in the periodic box `periodic` (every position inside
    /// it): neighbour searches then look through its faces.
    pub fn in_periodic_box(mut self, periodic: Option<PeriodicBox>) -> Tree {
        self.periodic = periodic;
        self
    }

    /// The periodic box, if any.
    pub fn periodic_box(&self) -> Option<&PeriodicBox> {
        self.periodic.as_ref()
    }

    /// a − b (m): in a periodic box between the nearest images.
    #[inline(always)]
    pub fn separation(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        match &self.periodic {
            None => [a[0] - b[0], a[1] - b[1], a[2] - b[2]],
            Some(p) => p.separation(a, b),
        }
    }

    /// Calls `f(j, r²)` for every particle j (original index) within `radius` of `x`; in a
    /// periodic box, with r that of j's nearest image.
    pub fn for_each_within(&self, x: &[f64; 3], radius: f64, mut f: impl FnMut(usize, f64)) {
        self.for_each_within_cell(x, radius, &mut f);
        if let Some(p) = &self.periodic {
            let mut shifts = Vec::new();
            p.image_shifts(x, x, radius, &mut shifts);
            for s in shifts {
                self.for_each_within_cell(&std::array::from_fn(|k| x[k] + s[k]), radius, &mut f);
            }
        }
    }

    /// [`Tree::for_each_within`] without looking through a periodic box's faces.
    fn for_each_within_cell(&self, x: &[f64; 3], radius: f64, f: &mut impl FnMut(usize, f64)) {
        let r2 = radius * radius;
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            // Distance from x to the cell (0 inside).
            let d2: f64 = x
                .iter()
                .zip(&node.centre)
                .map(|(xk, ck)| ((xk - ck).abs() - node.half).max(0.0).powi(2))
                .sum();
            if d2 > r2 {
                continue;
            }
            if node.is_leaf() {
                for s in node.start..node.end {
                    let p = &self.positions[s];
                    let q2 = (p[0] - x[0]).powi(2) + (p[1] - x[1]).powi(2) + (p[2] - x[2]).powi(2);
                    if q2 < r2 {
                        f(self.order[s], q2);
                    }
                }
            } else {
                stack.extend(node.child_indices());
            }
        }
    }
}

impl Tree {
    /// True when the particles are already in the tree's Morton order.
    pub fn is_identity_order(&self) -> bool {
        self.order.iter().enumerate().all(|(i, &j)| i == j)
    }

    /// Declares the caller's arrays reordered to Morton order (see [`permute`]): from now on
    /// particle index and tree order coincide.
    pub fn adopt_order(&mut self) {
        self.order = (0..self.order.len()).collect();
    }

    /// Indices of the leaf nodes, in Morton order.
    pub fn leaf_nodes(&self) -> &[usize] {
        &self.leaves
    }

    /// The walk groups of a pass over every particle: the nodes of at most [`GROUP_SIZE`]
    /// particles ([`Tree::active_groups`] with every particle active and one reach), which
    /// do not depend on which particles are active.
    pub fn groups(&self) -> &[usize] {
        &self.groups
    }

    /// The nodes a pass over the particles `active` selects (tree order; all: `None`) walks
    /// the tree from, in Morton order, each searched as far as the largest `reach`
    /// (m) of its active particles: the largest nodes holding at most [`GROUP_SIZE`] active
    /// particles, in a cell of at most [`GROUP_SPAN`], whose active particles' reaches lie
    /// within a factor [`REACH_SPREAD`] of each other (or leaves); none without an active
    /// particle.
    ///
    /// Octree leaves hold ~5 particles on average, too few to share a walk's cost. On a
    /// deep substep a node of 64 particles holds a few active ones, and a walk from each such
    /// node would be shared by those few: going up to the node that holds 64 active ones
    /// shares each walk among as many particles as a full step's, while the search (from the
    /// box of the active particles) grows far less. Every particle of a group scans the
    /// candidates within the group's largest reach, so a group of a dense interior particle
    /// and a surface or disc particle of several times its reach would make the interior one
    /// scan several times the candidates it needs.
    pub fn active_groups(
        &self,
        active: Option<&[bool]>,
        reach: impl Fn(usize) -> f64,
    ) -> Vec<usize> {
        let is_active = |s: usize| active.is_none_or(|a| a[s]);
        // Active particles before each tree position: a node's count is a difference.
        let mut before = Vec::with_capacity(self.positions.len() + 1);
        before.push(0usize);
        for s in 0..self.positions.len() {
            before.push(before[s] + is_active(s) as usize);
        }
        let alike = |r: std::ops::Range<usize>| {
            let (lo, hi) = r
                .filter(|&s| is_active(s))
                .map(&reach)
                .fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
                    (lo.min(x), hi.max(x))
                });
            hi <= REACH_SPREAD * lo
        };
        let mut groups = Vec::new();
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            let count = before[node.end] - before[node.start];
            if count == 0 {
                continue;
            }
            let small = count <= GROUP_SIZE && node.end - node.start <= GROUP_SPAN;
            if node.is_leaf() || (small && alike(self.range(n))) {
                groups.push(n);
            } else {
                stack.extend(node.child_indices());
            }
        }
        groups.sort_by_key(|&n| self.nodes[n].start);
        groups
    }

    /// Node `n`'s particles, in tree order.
    pub fn range(&self, n: usize) -> std::ops::Range<usize> {
        self.nodes[n].start..self.nodes[n].end
    }

    /// Tree-order indices of the particles in every leaf whose particles' bounding box comes
    /// within `reach` (+ `node_reach[n]` of the visited node, when given) of the box
    /// [`lo`, `hi`] (m), into `out` (cleared first). The box need not be a node's: a walk
    /// group's active particles, or their image through a periodic box's faces. One walk
    /// serves all the box's particles. The nodes' particle bounds, not their cells, are
    /// tested: a cell is often mostly empty (a leaf's few particles, a surface), and the
    /// particles a tighter test leaves out are out of reach anyway, so the walk opens fewer
    /// nodes and passes fewer candidates on, and the candidates in reach, in their order,
    /// are the same.
    pub fn near_box(
        &self,
        lo: [f64; 3],
        hi: [f64; 3],
        reach: f64,
        node_reach: Option<&[f64]>,
        out: &mut Vec<usize>,
    ) {
        out.clear();
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            let r = node_reach.map_or(reach, |nr| reach.max(nr[n]));
            let [b_lo, b_hi] = &self.bounds[n];
            let d2: f64 = (0..3)
                .map(|k| (b_lo[k] - hi[k]).max(lo[k] - b_hi[k]).max(0.0).powi(2))
                .sum();
            if d2 >= r * r {
                continue;
            }
            if node.is_leaf() {
                out.extend(node.start..node.end);
            } else {
                stack.extend(node.child_indices());
            }
        }
    }

    /// The largest of `values` (original order) over each node's particles.
    pub fn node_max(&self, values: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NEG_INFINITY; self.nodes.len()];
        // Children follow their parents, so a reverse pass sees children first.
        for n in (0..self.nodes.len()).rev() {
            let node = &self.nodes[n];
            out[n] = if node.is_leaf() {
                (node.start..node.end)
                    .map(|s| values[self.order[s]])
                    .fold(f64::NEG_INFINITY, f64::max)
            } else {
                node.child_indices()
                    .map(|c| out[c])
                    .fold(f64::NEG_INFINITY, f64::max)
            };
        }
        out
    }
}

/// `values` rearranged to the tree order `order` (`order[s]` is the original index of the
/// particle at tree position s).
pub fn permute<T: Clone>(values: &[T], order: &[usize]) -> Vec<T> {
    order.iter().map(|&i| values[i].clone()).collect()
}

/// The corners of the box bounding `points` (m).
pub fn bounding_box<'a>(points: impl Iterator<Item = &'a [f64; 3]>) -> ([f64; 3], [f64; 3]) {
    points.fold(
        ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
        |(mut lo, mut hi), p| {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
            (lo, hi)
        },
    )
}

/// Each node's particles' bounding box ([`Tree::bounds`]), from the leaves up (children
/// follow their parents in `nodes`): a leaf's from its particles, a parent's from its
/// children's corners.
fn particle_bounds(nodes: &[Node], positions: &[[f64; 3]]) -> Vec<[[f64; 3]; 2]> {
    let mut out = vec![[[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]]; nodes.len()];
    for n in (0..nodes.len()).rev() {
        let node = &nodes[n];
        let (lo, hi) = match node.is_leaf() {
            true => bounding_box(positions[node.start..node.end].iter()),
            false => bounding_box(node.child_indices().flat_map(|c| out[c].iter())),
        };
        out[n] = [lo, hi];
    }
    out
}

/// Splits node `n` (whose particles share the key bits above `shift`) into its octants.
fn split(nodes: &mut Vec<Node>, n: usize, keys: &[u64], shift: u32) {
    let (start, end) = (nodes[n].start, nodes[n].end);
    if end - start <= LEAF_SIZE || shift == 0 {
        return;
    }
    let shift = shift - 3;
    let octant = |k: u64| ((k >> shift) & 7) as usize;
    let mut bounds = [start; 9];
    for o in 0..8 {
        bounds[o + 1] = start + keys[start..end].partition_point(|&k| octant(k) <= o);
    }
    let (centre, half) = (nodes[n].centre, nodes[n].half);
    for o in 0..8 {
        if bounds[o + 1] == bounds[o] {
            continue;
        }
        let q = 0.5 * half;
        let c = [
            centre[0] + if o & 1 != 0 { q } else { -q },
            centre[1] + if o & 2 != 0 { q } else { -q },
            centre[2] + if o & 4 != 0 { q } else { -q },
        ];
        let child = nodes.len();
        nodes.push(Node {
            centre: c,
            half: q,
            start: bounds[o],
            end: bounds[o + 1],
            children: [NONE; 8],
        });
        nodes[n].children[o] = child as u32;
        split(nodes, child, keys, shift);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Particles on a lattice with a search reach that grows fortyfold across it, a third
    /// of them active: every group is in order, holds an active particle, at most
    /// GROUP_SIZE of them within a factor REACH_SPREAD in reach (or is a leaf), and the
    /// groups together hold every active particle once.
    #[test]
    fn active_groups_cover_the_active_particles_in_groups_of_like_reach() {
        let positions: Vec<[f64; 3]> = (0..20 * 20 * 20)
            .map(|i| [(i % 20) as f64, (i / 20 % 20) as f64, (i / 400) as f64])
            .collect();
        let mut tree = Tree::build(&positions);
        let x = permute(&positions, &tree.order);
        tree.adopt_order();
        let reach = |s: usize| 1.0 + 2.0 * x[s][0];
        let active: Vec<bool> = (0..x.len()).map(|s| s % 3 == 0).collect();
        for mask in [None, Some(&active[..])] {
            let is_active = |s: usize| mask.is_none_or(|a| a[s]);
            let groups = tree.active_groups(mask, reach);
            let mut covered = 0;
            let mut at = 0;
            for g in groups.iter().map(|&n| tree.range(n)) {
                assert!(g.start >= at, "groups out of order or overlapping");
                at = g.end;
                let act: Vec<usize> = g.clone().filter(|&s| is_active(s)).collect();
                assert!(!act.is_empty(), "a group without an active particle");
                covered += act.len();
                let (lo, hi) = act
                    .iter()
                    .map(|&s| reach(s))
                    .fold((f64::MAX, 0.0f64), |(l, h), r| (l.min(r), h.max(r)));
                let leaf = tree.leaves.iter().any(|&n| tree.range(n) == g);
                assert!(
                    leaf || act.len() <= GROUP_SIZE,
                    "{} active in a group",
                    act.len()
                );
                assert!(
                    leaf || hi <= REACH_SPREAD * lo,
                    "reaches {lo} to {hi} in a group"
                );
            }
            assert_eq!(covered, (0..x.len()).filter(|&s| is_active(s)).count());
            // The reach splits groups: fewer particles a group than where it is uniform.
            let uniform = tree.active_groups(mask, |_| 1.0);
            assert!(
                groups.len() > uniform.len(),
                "{} groups, {} uniform",
                groups.len(),
                uniform.len()
            );
        }
    }

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(spread_bits(0b101), 0b1_000_001);
        let k = spread_bits(1) | spread_bits(1) << 1 | spread_bits(1) << 2;
        assert_eq!(k, 0b111);
    }
}
