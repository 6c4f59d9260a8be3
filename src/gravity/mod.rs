//! Self-gravity: a Barnes–Hut walk of the [`Tree`] with monopole and quadrupole moments, and
//! direct summation as the reference it is tested against.
//!
//! A node of size l at distance d from the particle (to the node's centre of mass) is accepted
//! when l < θ d and the particle lies outside the node's bounding sphere about its centre of
//! mass, and, under the relative-error criterion ([`RelativeError`]), when its first neglected
//! term is small beside the particle's field; otherwise it is opened, and leaves are summed
//! particle by particle. The walk is made once per group of up to 64 particles, from the
//! nearest point of the group's cell. An accepted node far from the group beside the group's
//! own size enters one local (Taylor) expansion about the group's centre, evaluated at each
//! particle (cell–group interactions, as in PKDGRAV and Dehnen's FMM, but one-sided: each group
//! walks the tree, which keeps the walk parallel and the force on a particle independent of the
//! others' activity); the other accepted nodes are evaluated as multipoles at each particle.
//! The multipole and pair sums run over lists copied side by side so they evaluate as vectors.
//! Softening is the cubic-spline kernel of Hernquist & Katz (1989) with compact support ε =
//! max(ε_i, ε_j) (the form Gadget-2 uses): exactly Newtonian beyond ε, so a node is only
//! accepted as a multipole when all its particles lie beyond the softening, and tree and direct
//! summation then agree to the multipole error alone. Pairs are symmetric.
//!
//! The walk is one-sided, so an isolated body's accelerations sum to a net force; the fast
//! multipole method of [`mutual`] decides each interaction once for both sides instead.

pub mod mutual;

use crate::tree::Tree;
use multiversion::multiversion;
use rayon::prelude::*;

/// Newton's constant (m³ kg⁻¹ s⁻²).
pub use crate::planet::G;

/// The default opening angle θ (see the tests for the force error it gives).
pub const DEFAULT_OPENING_ANGLE: f64 = 0.7;

/// When the walk takes a node as a multipole rather than opening it.
#[derive(Debug, Clone, Copy)]
pub struct Opening<'a> {
    /// The node's edge must be less than θ times its distance from the group (radians).
    pub theta: f64,
    /// An error-controlled criterion besides θ, or `None` for θ alone.
    pub relative: Option<RelativeError<'a>>,
}

/// The relative-error opening criterion (Salmon & Warren 1994's error bound, as Gadget-2 and
/// SWIFT's adaptive criterion use it): the node's first neglected term, the octupole's
/// G M b³ / d⁵ (b the node's extent about its centre of mass, d its distance from the
/// group), must stay below `tolerance` times the group's smallest gravitational acceleration
/// of the last evaluation. Small nearby nodes, whose fields are small beside a particle's
/// whole field, are then taken whole where θ would open them, and large distant ones opened
/// further; θ stays as the cap on a node's size.
#[derive(Debug, Clone, Copy)]
pub struct RelativeError<'a> {
    /// ε, the relative force error a node may bring (dimensionless).
    pub tolerance: f64,
    /// Each particle's |a| from gravity at its last evaluation (m/s², original order); 0
    /// where unknown (the first evaluation), where the group's walk falls back to θ alone.
    pub previous_m_s2: &'a [f64],
}

impl From<f64> for Opening<'_> {
    /// θ alone.
    fn from(theta: f64) -> Self {
        Opening {
            theta,
            relative: None,
        }
    }
}

/// Mass moments of one tree node.
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    mass: f64,
    com: [f64; 3],
    /// Traceless quadrupole Q_ij = Σ m (3 s_i s_j − s² δ_ij) about the centre of mass,
    /// stored as xx, yy, zz, xy, xz, yz.
    quad: [f64; 6],
    /// Largest distance of a particle from the centre of mass (m).
    bmax: f64,
    /// Largest softening length in the node (m).
    eps_max: f64,
}

/// The tree with gravity moments, built only when gravity is on.
pub struct GravityTree<'a> {
    tree: &'a Tree,
    moments: Vec<Moments>,
    /// Masses and softening lengths in the tree's (Morton) order.
    masses: Vec<f64>,
    softening: Vec<f64>,
}

fn add_quad(q: &mut [f64; 6], m: f64, s: [f64; 3]) {
    let s2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
    q[0] += m * (3.0 * s[0] * s[0] - s2);
    q[1] += m * (3.0 * s[1] * s[1] - s2);
    q[2] += m * (3.0 * s[2] * s[2] - s2);
    q[3] += m * 3.0 * s[0] * s[1];
    q[4] += m * 3.0 * s[0] * s[2];
    q[5] += m * 3.0 * s[1] * s[2];
}

impl<'a> GravityTree<'a> {
    /// Computes the moments of every node of `tree` (bottom-up) for particles of
    /// `masses_kg` and softening lengths (support radii) `softening_m` (original order).
    pub fn new(tree: &'a Tree, masses_kg: &[f64], softening_m: &[f64]) -> Self {
        let masses: Vec<f64> = tree.order.iter().map(|&i| masses_kg[i]).collect();
        let softening: Vec<f64> = tree.order.iter().map(|&i| softening_m[i]).collect();
        let mut moments = vec![Moments::default(); tree.nodes.len()];
        // Children always follow their parent in `nodes`, so a reverse pass is bottom-up.
        for n in (0..tree.nodes.len()).rev() {
            let node = &tree.nodes[n];
            let mut m = Moments::default();
            let range = node.start..node.end;
            for s in range.clone() {
                m.mass += masses[s];
                for k in 0..3 {
                    m.com[k] += masses[s] * tree.positions[s][k];
                }
            }
            for k in 0..3 {
                m.com[k] /= m.mass;
            }
            if node.is_leaf() {
                for s in range.clone() {
                    let d = sub(tree.positions[s], m.com);
                    add_quad(&mut m.quad, masses[s], d);
                }
            } else {
                for c in node.child_indices() {
                    let cm = &moments[c];
                    let d = sub(cm.com, m.com);
                    for k in 0..6 {
                        m.quad[k] += cm.quad[k];
                    }
                    add_quad(&mut m.quad, cm.mass, d);
                }
            }
            m.bmax = range
                .clone()
                .map(|s| norm(sub(tree.positions[s], m.com)))
                .fold(0.0, f64::max);
            m.eps_max = range.map(|s| softening[s]).fold(0.0, f64::max);
            moments[n] = m;
        }
        GravityTree {
            tree,
            moments,
            masses,
            softening,
        }
    }

    /// Accelerations (m/s²) and potentials (J/kg) of every particle (original order) at
    /// opening angle `theta`. The tree is walked once per walk group (the nodes of up to 64
    /// particles, [`Tree::groups`]; octree leaves hold ~5, too few
    /// to share a walk's cost): a node is taken as a multipole for all the group's
    /// particles when it passes the opening test from the nearest point of the group's
    /// cell, otherwise its particles are summed directly.
    /// With `active` (tree order), only those particles' fields are computed (the others
    /// get zeros) and groups without one are not walked.
    pub fn accelerations<'o>(
        &self,
        opening: impl Into<Opening<'o>>,
        active: Option<&[bool]>,
    ) -> (Vec<[f64; 3]>, Vec<f64>) {
        let opening = opening.into();
        let t = self.tree;
        // The groups of a pass over every particle, so that a particle's force does not
        // depend on which others are active (on a substep, or on another rank).
        let chunks: Vec<Vec<([f64; 3], f64)>> = t
            .groups()
            .par_iter()
            .map_init(
                || {
                    (
                        Multipoles::default(),
                        Multipoles::default(),
                        NearParticles::default(),
                    )
                },
                |lists, &group| group_fields(self, group, &opening, active, lists),
            )
            .collect();
        let mut acc = vec![[0.0; 3]; t.positions.len()];
        let mut pot = vec![0.0; t.positions.len()];
        for (s, (a, p)) in chunks.into_iter().flatten().enumerate() {
            acc[t.order[s]] = a;
            pot[t.order[s]] = p;
        }
        (acc, pot)
    }

    /// The nodes whose field the group takes as one local expansion about its cell's centre
    /// (`whole`), the multipoles evaluated at each particle (`far`) and the particles summed
    /// one by one (`near`, the particles of the leaves the walk does not accept) for every
    /// particle of walk group `group`.
    fn interaction_lists(
        &self,
        group: usize,
        (theta, error_bound): (f64, Option<f64>),
        whole: &mut Multipoles,
        far: &mut Multipoles,
        near: &mut NearParticles,
    ) {
        let t = self.tree;
        whole.clear();
        far.clear();
        near.clear();
        let l = &t.nodes[group];
        let eps_group = self.moments[group].eps_max;
        // The group's particles lie within `reach` of its cell's centre.
        let reach = t.positions[l.start..l.end]
            .iter()
            .map(|&x| norm(sub(x, l.centre)))
            .fold(0.0, f64::max);
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &t.nodes[n];
            let m = &self.moments[n];
            // Distance from the node's centre of mass to the nearest point of the group's cell.
            let d2: f64 = (0..3)
                .map(|k| ((m.com[k] - l.centre[k]).abs() - l.half).max(0.0).powi(2))
                .sum();
            let d = d2.sqrt();
            let encloses = node.start <= l.start && l.end <= node.end;
            let small_error =
                || error_bound.is_none_or(|bound| m.mass * m.bmax.powi(3) <= bound * d2 * d2 * d);
            if !encloses
                && 2.0 * node.half < theta * d
                && d > m.bmax + eps_group.max(m.eps_max)
                && small_error()
            {
                // The expansion about the centre is truncated at third order in the offset:
                // its error, (reach/r)³ of the node's field, stays below the multipole's own
                // (its octupole) where the group is small beside the node's distance r.
                if reach < LOCAL_EXPANSION_REACH * theta * norm(sub(m.com, l.centre)) {
                    whole.push(m);
                } else {
                    far.push(m);
                }
            } else if node.is_leaf() {
                for j in node.start..node.end {
                    near.push(j, t.positions[j], self.masses[j], self.softening[j]);
                }
            } else {
                stack.extend(node.child_indices());
            }
        }
    }

    /// The field at tree particle `s` from its group's local expansion (and its centre) and
    /// interaction lists.
    #[inline(always)]
    fn field_at(
        &self,
        s: usize,
        (local, centre): (&Local, [f64; 3]),
        far: &Multipoles,
        near: &NearParticles,
    ) -> ([f64; 3], f64) {
        let x = self.tree.positions[s];
        let (mut a, mut phi) = local.field_at(sub(x, centre));
        let (far_a, far_phi) = far.field_at(x);
        let (near_a, near_phi) = near.field_at(s, x, self.softening[s]);
        for k in 0..3 {
            a[k] += far_a[k] + near_a[k];
        }
        phi += far_phi + near_phi;
        ([G * a[0], G * a[1], G * a[2]], G * phi)
    }
}

/// The fields at the particles of walk group `group` (tree order; zeros for the inactive),
/// with `lists` as scratch. Compiled once more for AVX2 and chosen at run time where the
/// processor has it: the sums over the lists' blocks then run four lanes wide, with the same
/// results (Rust contracts no multiply–add into FMA, so every operation rounds as in the
/// baseline build). A free function, not a method: multiversion cannot clone one that
/// takes `self`.
#[multiversion(targets("x86_64+avx2+fma"))]
fn group_fields(
    g: &GravityTree,
    group: usize,
    opening: &Opening,
    active: Option<&[bool]>,
    (whole, far, near): &mut (Multipoles, Multipoles, NearParticles),
) -> Vec<([f64; 3], f64)> {
    let t = g.tree;
    let is_active = |s: usize| active.is_none_or(|a| a[t.order[s]]);
    let node = &t.nodes[group];
    let range = node.start..node.end;
    let mut fields = vec![([0.0; 3], 0.0); range.len()];
    if !range.clone().any(is_active) {
        return fields;
    }
    // The relative criterion in units of G (M b³ ≤ ε a_min d⁵ / G), from the group's active
    // particles; unknown (0) anywhere in the group leaves θ alone.
    let error_bound = opening.relative.and_then(|r| {
        let a_min = range
            .clone()
            .filter(|&s| is_active(s))
            .map(|s| r.previous_m_s2[t.order[s]])
            .fold(f64::INFINITY, f64::min);
        (a_min > 0.0 && a_min.is_finite()).then(|| r.tolerance * a_min / G)
    });
    g.interaction_lists(group, (opening.theta, error_bound), whole, far, near);
    let local = whole.local_at(node.centre);
    // A plain loop, not an iterator adapter: the adapter's `fold` is a generic function of
    // its own, compiled for the baseline, and the sums would run there.
    for (field, s) in fields.iter_mut().zip(range) {
        if is_active(s) {
            *field = g.field_at(s, (&local, node.centre), far, near);
        }
    }
    fields
}

/// A node joins a group's local expansion when the group's particles lie within this
/// fraction of θ times the node's distance from the group's centre. Measured on the 1e4
/// iron/granite planet at θ = 0.7 (`tests/gravity.rs`): 0.5 raises the RMS force error from
/// 0.124 % to 0.211 %, 0.3 to 0.131 %, 0.2 leaves it at 0.124 %; the tree-gravity bench at
/// 1e5 takes 16 % less time with 0.2 than without the expansion.
const LOCAL_EXPANSION_REACH: f64 = 0.2;

/// The far field of the nodes a leaf takes as a whole, as a Taylor expansion about the
/// leaf's centre c, in units of G: with δ = x − c,
/// a(x) = A + J·δ + ½ K:δδ and φ(x) = φ0 − A·δ − ½ δ·J·δ − ⅙ K⋮δδδ
/// (J = ∂a/∂x and K = ∂²a/∂x², both symmetric). The monopoles enter to third order in δ,
/// the quadrupoles to second: the quadrupole's third-order term is smaller than the
/// monopole's by (b/d)², b the node's extent and d its distance.
#[derive(Debug, Clone, Copy, Default)]
struct Local {
    phi: f64,
    a: [f64; 3],
    /// xx, yy, zz, xy, xz, yz.
    j: [f64; 6],
    /// xxx, yyy, zzz, xxy, xxz, xyy, yyz, xzz, yzz, xyz.
    k: [f64; 10],
}

impl Local {
    /// The expansion's field at offset `d` = x − c from its centre.
    #[inline(always)]
    fn field_at(&self, d: [f64; 3]) -> ([f64; 3], f64) {
        let (j, k) = (&self.j, &self.k);
        let (xx, yy, zz) = (d[0] * d[0], d[1] * d[1], d[2] * d[2]);
        let (xy, xz, yz) = (d[0] * d[1], d[0] * d[2], d[1] * d[2]);
        // K:δδ, component by component.
        let kdd = [
            k[0] * xx + k[5] * yy + k[7] * zz + 2.0 * (k[3] * xy + k[4] * xz + k[9] * yz),
            k[3] * xx + k[1] * yy + k[8] * zz + 2.0 * (k[5] * xy + k[9] * xz + k[6] * yz),
            k[4] * xx + k[6] * yy + k[2] * zz + 2.0 * (k[9] * xy + k[7] * xz + k[8] * yz),
        ];
        let jd = [
            j[0] * d[0] + j[3] * d[1] + j[4] * d[2],
            j[3] * d[0] + j[1] * d[1] + j[5] * d[2],
            j[4] * d[0] + j[5] * d[1] + j[2] * d[2],
        ];
        let a = [
            self.a[0] + jd[0] + 0.5 * kdd[0],
            self.a[1] + jd[1] + 0.5 * kdd[1],
            self.a[2] + jd[2] + 0.5 * kdd[2],
        ];
        let dot = |u: [f64; 3]| u[0] * d[0] + u[1] * d[1] + u[2] * d[2];
        let phi = self.phi - dot(self.a) - 0.5 * dot(jd) - dot(kdd) / 6.0;
        (a, phi)
    }
}

/// The particles a walk group sums one by one, copied side by side in blocks of [`LANES`] (as
/// [`Multipoles`]), so that the softened pair sum runs as vectors. The last block is padded
/// with massless particles far away.
#[derive(Default)]
struct NearParticles {
    blocks: Vec<ParticleBlock>,
    len: usize,
}

#[derive(Clone, Copy)]
struct ParticleBlock {
    x: [[f64; LANES]; 3],
    mass: [f64; LANES],
    softening: [f64; LANES],
    /// Tree index, so a particle skips itself.
    index: [usize; LANES],
}

const PADDING_PARTICLES: ParticleBlock = ParticleBlock {
    x: [[PADDING_DISTANCE_M; LANES]; 3],
    mass: [0.0; LANES],
    softening: [1.0; LANES],
    index: [usize::MAX; LANES],
};

impl NearParticles {
    fn clear(&mut self) {
        self.blocks.clear();
        self.len = 0;
    }

    fn push(&mut self, index: usize, x: [f64; 3], mass: f64, softening: f64) {
        let l = self.len % LANES;
        if l == 0 {
            self.blocks.push(PADDING_PARTICLES);
        }
        let b = self.blocks.last_mut().expect("a block was just pushed");
        for (axis, &c) in b.x.iter_mut().zip(&x) {
            axis[l] = c;
        }
        b.mass[l] = mass;
        b.softening[l] = softening;
        b.index[l] = index;
        self.len += 1;
    }

    /// The softened field at tree particle `s` (position `x`, softening `eps_s`) of every
    /// particle but itself, in units of G: each lane keeps its own sums. Where the processor
    /// has AVX2 the blocks run through [`Self::field_at_avx2`], with the same result to the bit.
    #[inline(always)]
    fn field_at(&self, s: usize, x: [f64; 3], eps_s: f64) -> ([f64; 3], f64) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { self.field_at_avx2(s, x, eps_s) };
        }
        self.field_at_portable(s, x, eps_s)
    }

    /// [`Self::field_at`] in plain Rust, which the compiler vectorises as it can.
    #[inline(always)]
    fn field_at_portable(&self, s: usize, x: [f64; 3], eps_s: f64) -> ([f64; 3], f64) {
        let mut sums = [[0.0; LANES]; 4];
        for b in &self.blocks {
            let terms = b.softened_terms(s, x, eps_s);
            for (sum, term) in sums.iter_mut().zip(&terms).take(3) {
                for l in 0..LANES {
                    sum[l] -= term[l];
                }
            }
            for l in 0..LANES {
                sums[3][l] += terms[3][l];
            }
        }
        lane_totals(sums)
    }

    /// [`Self::field_at`] in explicit AVX2 vectors, so that a block whose four pairs all lie
    /// beyond their softening takes the Newtonian field alone (one square root and one
    /// division for four pairs). Beside a group, almost every block of its near list is such
    /// a block (97 % of the pairs of the 1e5 granite planet lie beyond the softening). The
    /// compiler does not find this path by itself: written as a branch per block in plain
    /// Rust, it scalarises the Newtonian lanes. The other blocks take the softened sums of
    /// [`ParticleBlock::softened_terms`]. Each lane's operations are the portable path's, in
    /// its order and without fused multiply–adds, so the result is the same to the bit.
    /// (`std::arch` rather than a vector crate: `wide` fixes its width when it is compiled,
    /// which the portable build makes SSE2, and `std::simd` is not stable.)
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn field_at_avx2(&self, s: usize, x: [f64; 3], eps_s: f64) -> ([f64; 3], f64) {
        use std::arch::x86_64::*;
        let load = |v: &[f64; LANES]| {
            // SAFETY: `v` holds four f64 values; the load takes no alignment.
            unsafe { _mm256_loadu_pd(v.as_ptr()) }
        };
        let target = x.map(|c| _mm256_set1_pd(c));
        let eps_target = _mm256_set1_pd(eps_s);
        let one = _mm256_set1_pd(1.0);
        let mut sums = [_mm256_setzero_pd(); 4];
        for b in &self.blocks {
            let r: [__m256d; 3] = std::array::from_fn(|k| _mm256_sub_pd(target[k], load(&b.x[k])));
            let r2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(r[0], r[0]), _mm256_mul_pd(r[1], r[1])),
                _mm256_mul_pd(r[2], r[2]),
            );
            let d = _mm256_sqrt_pd(r2);
            let eps = _mm256_max_pd(eps_target, load(&b.softening));
            // Beyond the softening, and not the target itself (d = 0 where ε = 0).
            let newtonian = _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_GE_OQ>(d, eps),
                _mm256_cmp_pd::<_CMP_GT_OQ>(d, _mm256_setzero_pd()),
            );
            if _mm256_movemask_pd(newtonian) == 0b1111 {
                let inv = _mm256_div_pd(one, d);
                let m = load(&b.mass);
                let mf = _mm256_mul_pd(m, _mm256_mul_pd(_mm256_mul_pd(inv, inv), inv));
                for k in 0..3 {
                    sums[k] = _mm256_sub_pd(sums[k], _mm256_mul_pd(mf, r[k]));
                }
                // φ = −m/r: adding m·(−1/r) rounds as subtracting m/r.
                sums[3] = _mm256_sub_pd(sums[3], _mm256_mul_pd(m, inv));
            } else {
                let terms = b.softened_terms(s, x, eps_s);
                for k in 0..3 {
                    sums[k] = _mm256_sub_pd(sums[k], load(&terms[k]));
                }
                sums[3] = _mm256_add_pd(sums[3], load(&terms[3]));
            }
        }
        let mut lanes = [[0.0; LANES]; 4];
        for (lane, sum) in lanes.iter_mut().zip(sums) {
            // SAFETY: `lane` has room for four f64 values; the store takes no alignment.
            unsafe { _mm256_storeu_pd(lane.as_mut_ptr(), sum) };
        }
        lane_totals(lanes)
    }
}

impl ParticleBlock {
    /// Each lane's softened field at tree particle `s` (position `x`, softening `eps_s`) in
    /// units of G, as the terms m f r (three axes) and m φ that the sums take; zero for `s`
    /// itself. The pair's branches are selections, so the block runs as vectors.
    #[inline(always)]
    fn softened_terms(&self, s: usize, x: [f64; 3], eps_s: f64) -> [[f64; LANES]; 4] {
        let mut terms = [[0.0; LANES]; 4];
        #[allow(clippy::needless_range_loop)]
        for l in 0..LANES {
            let r = [
                x[0] - self.x[0][l],
                x[1] - self.x[1][l],
                x[2] - self.x[2][l],
            ];
            let m = if self.index[l] == s {
                0.0
            } else {
                self.mass[l]
            };
            let (fac, pot) = softened(r, eps_s.max(self.softening[l]));
            terms[0][l] = m * fac * r[0];
            terms[1][l] = m * fac * r[1];
            terms[2][l] = m * fac * r[2];
            terms[3][l] = m * pot;
        }
        terms
    }
}

/// The acceleration and potential summed over lanes, from per-lane sums of the three
/// axes and the potential.
#[inline(always)]
fn lane_totals(sums: [[f64; LANES]; 4]) -> ([f64; 3], f64) {
    let total = |c: usize| sums[c].iter().sum::<f64>();
    ([total(0), total(1), total(2)], total(3))
}

/// The nodes a walk group takes as multipoles, their moments copied side by side in blocks
/// of [`LANES`], so that each of the group's particles reads them in order and evaluates a block
/// at once. The last block is padded with massless nodes far away, which add exactly zero.
#[derive(Default)]
struct Multipoles {
    blocks: Vec<MultipoleBlock>,
    len: usize,
}

// Nodes evaluated side by side: independent sums the compiler can hold in one vector
// register each, as wide as the SPH pair loops' lanes.
use crate::kernel::LANES;

/// Where padding nodes sit (m): far enough that their (zero) field stays finite and zero.
const PADDING_DISTANCE_M: f64 = 1e100;

#[derive(Clone, Copy)]
struct MultipoleBlock {
    com: [[f64; LANES]; 3],
    mass: [f64; LANES],
    /// Traceless quadrupole, xx, yy, zz, xy, xz, yz.
    quad: [[f64; LANES]; 6],
}

/// What both sums over a block need of one lane at target point x.
struct Lane {
    /// x minus the node's centre of mass (m).
    r: [f64; 3],
    /// Traceless quadrupole, xx, yy, zz, xy, xz, yz.
    q: [f64; 6],
    /// Mass (kg).
    m: f64,
    /// 1/|r|.
    inv: f64,
    /// Q·r and r·Q·r.
    qr: [f64; 3],
    rqr: f64,
}

impl MultipoleBlock {
    /// Lane `l` seen from `x`: one lane index addresses thirteen arrays at once.
    #[inline(always)]
    fn lane(&self, l: usize, x: [f64; 3]) -> Lane {
        let r = [
            x[0] - self.com[0][l],
            x[1] - self.com[1][l],
            x[2] - self.com[2][l],
        ];
        let q = std::array::from_fn(|k| self.quad[k][l]);
        let qr = [
            q[0] * r[0] + q[3] * r[1] + q[4] * r[2],
            q[3] * r[0] + q[1] * r[1] + q[5] * r[2],
            q[4] * r[0] + q[5] * r[1] + q[2] * r[2],
        ];
        Lane {
            r,
            q,
            m: self.mass[l],
            inv: 1.0 / (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt(),
            qr,
            rqr: r[0] * qr[0] + r[1] * qr[1] + r[2] * qr[2],
        }
    }
}

const PADDING_BLOCK: MultipoleBlock = MultipoleBlock {
    com: [[PADDING_DISTANCE_M; LANES]; 3],
    mass: [0.0; LANES],
    quad: [[0.0; LANES]; 6],
};

impl Multipoles {
    fn clear(&mut self) {
        self.blocks.clear();
        self.len = 0;
    }

    fn push(&mut self, m: &Moments) {
        let l = self.len % LANES;
        if l == 0 {
            self.blocks.push(PADDING_BLOCK);
        }
        let b = self.blocks.last_mut().expect("a block was just pushed");
        b.mass[l] = m.mass;
        for k in 0..3 {
            b.com[k][l] = m.com[k];
        }
        for k in 0..6 {
            b.quad[k][l] = m.quad[k];
        }
        self.len += 1;
    }

    /// The local expansion about `c` of the field of every node in the list (M2L), the
    /// lanes summed apart as in [`Multipoles::field_at`].
    #[inline(always)]
    fn local_at(&self, c: [f64; 3]) -> Local {
        let mut s = [[0.0; LANES]; 20];
        for b in &self.blocks {
            #[allow(clippy::needless_range_loop)]
            for l in 0..LANES {
                let Lane {
                    r,
                    q,
                    m,
                    inv,
                    qr,
                    rqr,
                } = b.lane(l, c);
                let inv2 = inv * inv;
                let f3 = inv2 * inv;
                let f5 = f3 * inv2;
                let f7 = f5 * inv2;
                let f9 = f7 * inv2;
                // φ0 and A: the monopole and quadrupole field at c (as `field_at`).
                s[0][l] += -m * inv - 0.5 * rqr * f5;
                let radial = -m * f3 - 2.5 * rqr * f7;
                for i in 0..3 {
                    s[1 + i][l] += radial * r[i] + qr[i] * f5;
                }
                // J = ∂a/∂x: monopole M (3 r r / r⁵ − I / r³) and the quadrupole's
                // 17.5 rQr r r / r⁹ − 2.5 (rQr I + 2 r⊗Qr + 2 Qr⊗r) / r⁷ + Q / r⁵.
                let mono = 3.0 * m * f5 + 17.5 * rqr * f9;
                let diag = -m * f3 - 2.5 * rqr * f7;
                let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
                for (n, &(i, j)) in pairs.iter().enumerate() {
                    let delta = if i == j { diag } else { 0.0 };
                    s[4 + n][l] += mono * r[i] * r[j] + delta
                        - 5.0 * f7 * (r[i] * qr[j] + r[j] * qr[i])
                        + q[n] * f5;
                }
                // K = ∂²a/∂x² of the monopole: M (−15 r r r / r⁷ + 3 (r I)_sym / r⁵).
                let (m15, m3) = (-15.0 * m * f7, 3.0 * m * f5);
                let triples = [
                    (0, 0, 0),
                    (1, 1, 1),
                    (2, 2, 2),
                    (0, 0, 1),
                    (0, 0, 2),
                    (0, 1, 1),
                    (1, 1, 2),
                    (0, 2, 2),
                    (1, 2, 2),
                    (0, 1, 2),
                ];
                for (n, &(i, j, k)) in triples.iter().enumerate() {
                    let d = |a: usize, b: usize| if a == b { 1.0 } else { 0.0 };
                    s[10 + n][l] += m15 * r[i] * r[j] * r[k]
                        + m3 * (r[i] * d(j, k) + r[j] * d(i, k) + r[k] * d(i, j));
                }
            }
        }
        let total = |c: usize| s[c].iter().sum::<f64>();
        Local {
            phi: total(0),
            a: [total(1), total(2), total(3)],
            j: std::array::from_fn(|n| total(4 + n)),
            k: std::array::from_fn(|n| total(10 + n)),
        }
    }

    /// The summed monopole and quadrupole field at `x`, in units of G:
    /// φ = −M/d − ½ r·Q·r/d⁵, a = −∇φ. Floating-point sums are not reassociated by the
    /// compiler, so each lane keeps its own partial sums (which lets the arithmetic of a
    /// block run as vectors).
    #[inline(always)]
    fn field_at(&self, x: [f64; 3]) -> ([f64; 3], f64) {
        let mut sums = [[0.0; LANES]; 4];
        for b in &self.blocks {
            #[allow(clippy::needless_range_loop)]
            for l in 0..LANES {
                let Lane {
                    r, m, inv, qr, rqr, ..
                } = b.lane(l, x);
                let inv2 = inv * inv;
                let inv3 = inv2 * inv;
                let inv5 = inv3 * inv2;
                let radial = -m * inv3 - 2.5 * rqr * inv5 * inv2;
                sums[0][l] += radial * r[0] + qr[0] * inv5;
                sums[1][l] += radial * r[1] + qr[1] * inv5;
                sums[2][l] += radial * r[2] + qr[2] * inv5;
                sums[3][l] += -m * inv - 0.5 * rqr * inv5;
            }
        }
        lane_totals(sums)
    }
}

/// The softened field of a unit mass at offset `r` (target minus source) with softening
/// support `eps`: (f, φ) with acceleration −f r and potential φ, cubic-spline softening
/// inside (Hernquist & Katz 1989), Newtonian outside; in units of G. The three branches are
/// each computed and one selected, so that a block of pairs runs as vectors; at r = 0 the
/// discarded Newtonian branch is infinite and the inner one is finite.
#[inline(always)]
fn softened(r: [f64; 3], eps: f64) -> (f64, f64) {
    let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    let d = r2.sqrt();
    let inv = 1.0 / d;
    let h_inv = 1.0 / eps;
    let u = d * h_inv;
    let h3 = h_inv * h_inv * h_inv;
    let inv_u = 1.0 / u;
    let (inner_f, inner_p) = (
        h3 * (10.666666666667 + u * u * (32.0 * u - 38.4)),
        h_inv * (-2.8 + u * u * (5.333333333333 + u * u * (6.4 * u - 9.6))),
    );
    let (outer_f, outer_p) = (
        h3 * (21.333333333333 - 48.0 * u + 38.4 * u * u
            - 10.666666666667 * u * u * u
            - 0.066666666667 * inv_u * inv_u * inv_u),
        h_inv
            * (-3.2
                + 0.066666666667 * inv_u
                + u * u * (10.666666666667 + u * (-16.0 + u * (9.6 - 2.133333333333 * u)))),
    );
    if d >= eps {
        (inv * inv * inv, -inv)
    } else if u < 0.5 {
        (inner_f, inner_p)
    } else {
        (outer_f, outer_p)
    }
}

/// Adds the softened field of mass `m` at offset `r` (target minus source) with softening
/// support `eps` to `a` and `phi`, in units of G (the caller multiplies once per particle).
#[inline]
fn pair(r: [f64; 3], m: f64, eps: f64, a: &mut [f64; 3], phi: &mut f64) {
    let (f, pot) = softened(r, eps);
    for k in 0..3 {
        a[k] -= m * f * r[k];
    }
    *phi += m * pot;
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Direct summation with the same softening: the reference for tests.
pub fn direct(
    positions: &[[f64; 3]],
    masses: &[f64],
    softening: &[f64],
) -> (Vec<[f64; 3]>, Vec<f64>) {
    (0..positions.len())
        .into_par_iter()
        .map(|i| direct_field(i, positions, masses, softening))
        .unzip()
}

/// The field (m/s², J/kg) at particle `i` by direct summation over all the others.
fn direct_field(
    i: usize,
    positions: &[[f64; 3]],
    masses: &[f64],
    softening: &[f64],
) -> ([f64; 3], f64) {
    let x = positions[i];
    let (mut a, mut phi) = ([0.0; 3], 0.0);
    for (j, y) in positions.iter().enumerate() {
        if i != j {
            let eps = softening[i].max(softening[j]);
            pair(sub(x, *y), masses[j], eps, &mut a, &mut phi);
        }
    }
    ([G * a[0], G * a[1], G * a[2]], G * phi)
}

/// RMS of |a_tree − a_direct| / |a_direct| at opening angle `theta` (and relative error
/// `tolerance`, against the field of θ alone as the last evaluation's): what the tree's
/// approximation costs in accuracy. Direct summation is O(N) a particle, so the RMS is taken
/// over every k-th particle, k chosen so that at most `samples` are compared (all of them
/// when N ≤ `samples`); the tree field is computed for all, as in a run.
pub fn tree_force_error(
    positions: &[[f64; 3]],
    masses: &[f64],
    softening: &[f64],
    theta: f64,
    tolerance: Option<f64>,
    samples: usize,
) -> f64 {
    force_error((positions, masses, softening), samples, |g| {
        let mut approx = g.accelerations(theta, None).0;
        if let Some(tolerance) = tolerance {
            let previous_m_s2: Vec<f64> = approx.iter().map(|&a| norm(a)).collect();
            let relative = Some(RelativeError {
                tolerance,
                previous_m_s2: &previous_m_s2,
            });
            approx = g.accelerations(Opening { theta, relative }, None).0;
        }
        approx
    })
}

/// As [`tree_force_error`], for the fast multipole method ([`mutual`]) at opening angle
/// `theta`.
pub fn fmm_force_error(
    positions: &[[f64; 3]],
    masses: &[f64],
    softening: &[f64],
    theta: f64,
    samples: usize,
) -> f64 {
    force_error((positions, masses, softening), samples, |g| {
        g.mutual_accelerations(theta, None).0
    })
}

/// The RMS relative error against direct summation, over at most `samples` particles, of the
/// field `approx` computes on the tree of the particles (positions, masses, softening).
fn force_error(
    (positions, masses, softening): (&[[f64; 3]], &[f64], &[f64]),
    samples: usize,
    approx: impl FnOnce(&GravityTree) -> Vec<[f64; 3]>,
) -> f64 {
    let n = positions.len();
    let stride = n.div_ceil(samples.max(1)).max(1);
    let sampled: Vec<usize> = (0..n).step_by(stride).collect();
    let tree = Tree::build(positions);
    let approx = approx(&GravityTree::new(&tree, masses, softening));
    let sum: f64 = sampled
        .par_iter()
        .map(|&i| {
            let (b, _) = direct_field(i, positions, masses, softening);
            let a = approx[i];
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            norm(d).powi(2) / norm(b).powi(2).max(f64::MIN_POSITIVE)
        })
        .sum();
    (sum / sampled.len().max(1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(d: f64, eps: f64) -> (f64, f64) {
        let (mut a, mut phi) = ([0.0; 3], 0.0);
        pair([d, 0.0, 0.0], 1.0, eps, &mut a, &mut phi);
        (G * a[0], G * phi)
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx2_near_field_is_the_portable_one_to_the_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("SKIPPED: this processor has no AVX2, so only the portable path runs");
            return;
        }
        // Sources on a spiral around the target at the origin, from well inside the
        // softening (ε = 1 m) to far beyond it, with the target itself among them: blocks
        // of four Newtonian pairs, mixed blocks, and the padded last block.
        let mut near = NearParticles::default();
        let n = 203;
        for j in 0..n {
            let (r, t) = (0.05 * j as f64, 0.7 * j as f64);
            let x = [r * t.cos(), r * t.sin(), 0.3 * r * (1.3 * t).cos()];
            near.push(j, x, 1.0 + 0.01 * j as f64, 0.5 + 0.005 * j as f64);
        }
        near.push(n, [0.0; 3], 2.0, 1.0);
        let newtonian_blocks = near
            .blocks
            .iter()
            .filter(|b| (0..LANES).all(|l| norm([b.x[0][l], b.x[1][l], b.x[2][l]]) >= 1.5))
            .count();
        assert!(newtonian_blocks > 10 && newtonian_blocks < near.blocks.len() - 2);
        for target in [n, 0, n + 1] {
            let x = [0.0; 3];
            // SAFETY: the processor has AVX2, checked above.
            let fast = unsafe { near.field_at_avx2(target, x, 1.0) };
            let portable = near.field_at_portable(target, x, 1.0);
            assert_eq!(fast.0.map(f64::to_bits), portable.0.map(f64::to_bits));
            assert_eq!(fast.1.to_bits(), portable.1.to_bits());
            assert!(fast.1 < 0.0 && fast.1.is_finite());
        }
    }

    #[test]
    fn spline_softening_is_continuous_and_newtonian_beyond_its_support() {
        let eps = 2.0;
        for u in [0.5, 1.0] {
            let (a0, p0) = field(u * eps * (1.0 - 1e-9), eps);
            let (a1, p1) = field(u * eps * (1.0 + 1e-9), eps);
            assert!((a0 - a1).abs() < 1e-6 * a1.abs(), "force jumps at u = {u}");
            assert!(
                (p0 - p1).abs() < 1e-6 * p1.abs(),
                "potential jumps at u = {u}"
            );
        }
        let (a, p) = field(3.0, eps);
        assert!((a + G / 9.0).abs() < 1e-15 && (p + G / 3.0).abs() < 1e-15);
        // The force is the gradient of the potential inside the kernel too.
        for u in [0.1, 0.3, 0.7, 0.9] {
            let d = u * eps;
            let h = 1e-6;
            let dphi = (field(d + h, eps).1 - field(d - h, eps).1) / (2.0 * h);
            assert!(
                (field(d, eps).0 + dphi).abs() < 1e-6 * dphi.abs(),
                "u = {u}"
            );
        }
    }
}
