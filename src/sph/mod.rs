//! SPH estimates over the engine's [`Tree`]: smoothing lengths from a fixed neighbour number,
//! the density of eq. 7 with the free-surface correction of eqs. 3–6, and (in [`forces`]) the
//! symmetric momentum and energy equations.

pub mod evolved;
pub mod forces;
pub mod surface;
pub mod variational;

use crate::kernel::Kernel;
use crate::tree::{bounding_box, permute, Tree};
use multiversion::multiversion;
use rayon::prelude::*;
use surface::{SurfaceCorrection, SurfaceEstimator};
use variational::{SupportRow, SupportTerms};

/// Per-particle density estimates (original particle order).
#[derive(Debug, Clone)]
pub struct DensityEstimate {
    /// ρ_i = Σ_j m_j W(r_ij, H_i), self term included (kg/m³).
    pub rho_kg_m3: Vec<f64>,
    /// The free-surface-corrected density (kg/m³), by the estimator asked for.
    pub rho_corrected_kg_m3: Vec<f64>,
    /// Kernel support radius H_i enclosing exactly the neighbour number (m).
    pub h_m: Vec<f64>,
    /// The kernel imbalance f_imb of eq. 4.
    pub f_imb: Vec<f64>,
    /// Particles whose linear surface estimate fell back to the uniform one.
    pub surface_fallbacks: usize,
}

/// Runs `per_particle(i, candidates)` for every particle i in tree order, walking the tree
/// once per group of particles ([`Tree::active_groups`]): `candidates` are the tree-order
/// indices of the particles within the largest `reach(i)` of the group's active particles
/// of the box bounding them, or, with `neighbour_reach = (per node, per particle)`, within
/// the larger of that and the particle's own reach (gather–scatter pairs). Results come back
/// in tree order. Particle arrays must be in tree order. With `active`, only the active
/// particles are computed (the others get `T::default()`).
pub(crate) fn per_group<T: Send + Default>(
    tree: &Tree,
    reach: impl Fn(usize) -> f64 + Sync,
    neighbour_reach: Option<(&[f64], &[f64])>,
    active: Option<&[bool]>,
    per_particle: impl Fn(usize, &Candidates, &mut Scratch) -> T + Sync,
) -> Vec<T> {
    let groups = tree.active_groups(active, &reach);
    let x = &tree.positions;
    let is_active = |i: usize| active.is_none_or(|a| a[i]);
    // Each group writes its particles' results straight into its own slice of the output
    // (the groups are disjoint and in sequence): no per-group vectors to gather and copy,
    // which at 6.4e6 particles would hold the results twice.
    let mut out: Vec<T> = std::iter::repeat_with(T::default).take(x.len()).collect();
    let mut slots = Vec::with_capacity(groups.len());
    let mut rest = &mut out[..];
    let mut at = 0;
    for range in groups.iter().map(|&n| tree.range(n)) {
        assert!(range.start >= at, "groups must be disjoint and in sequence");
        let tail = std::mem::take(&mut rest).split_at_mut(range.start - at).1;
        let (slot, tail) = tail.split_at_mut(range.len());
        slots.push(slot);
        rest = tail;
        at = range.end;
    }
    // In a periodic box the group's images through the faces are searched too, as far as
    // the largest reach of any pair (the root's node reach).
    let widest = |reach: f64| neighbour_reach.map_or(reach, |r| reach.max(r.0[0]));
    groups.into_par_iter().zip(slots).for_each_init(
        || {
            let buffers = (Vec::new(), Vec::new());
            (buffers, Candidates::default(), Scratch::default())
        },
        |((cands, shifts), near, scratch), (group, slot)| {
            let range = tree.range(group);
            let actives = || range.clone().filter(|&i| is_active(i));
            // Only the active particles' reaches: an inactive particle's is not searched
            // for, and in a group of a deep substep most particles are inactive.
            let group_reach = actives().map(&reach).fold(0.0, f64::max);
            // The search is from the box bounding the group's active particles, not from
            // its cell: with a few of its particles active (the deep rungs of a block step)
            // that box is far smaller, and so are the candidates every active particle scans.
            // The candidates within reach of each particle, and their order, are the same.
            let (lo, hi) = bounding_box(actives().map(|i| &x[i]));
            let node_reach = neighbour_reach.map(|r| r.0);
            tree.near_box(lo, hi, group_reach, node_reach, cands);
            // The walk takes whole leaves, many of whose particles are out of reach: one
            // test per candidate here saves one per candidate and particle in the sums.
            let own_reach = neighbour_reach.map(|r| r.1);
            near.clear();
            near.append_near_box(cands, x, [0.0; 3], own_reach, &lo, &hi, group_reach);
            if let Some(p) = tree.periodic_box() {
                p.image_shifts(&lo, &hi, widest(group_reach), shifts);
                for &s in shifts.iter() {
                    let image = |c: [f64; 3]| std::array::from_fn(|k| c[k] + s[k]);
                    tree.near_box(image(lo), image(hi), group_reach, node_reach, cands);
                    near.append_near_box(cands, x, s, own_reach, &lo, &hi, group_reach);
                }
            }
            for (value, i) in slot.iter_mut().zip(range) {
                if is_active(i) {
                    *value = per_particle(i, near, scratch);
                }
            }
        },
    );
    out
}

/// A group's neighbour candidates, their positions and own reaches copied side by side, so
/// that every particle's scan over them reads memory in order.
#[derive(Default)]
pub(crate) struct Candidates {
    /// Tree-order indices.
    pub idx: Vec<usize>,
    /// Positions (m), one array a coordinate.
    x: [Vec<f64>; 3],
    /// Each candidate's own reach (m; 0 where pairs only count within the particle's).
    reach: Vec<f64>,
}

impl Candidates {
    /// Empties the candidate list.
    fn clear(&mut self) {
        self.idx.clear();
        for col in self.x.iter_mut() {
            col.clear();
        }
        self.reach.clear();
    }

    /// Appends those of the particles `idx` (tree order) of `x`, seen at x − `shift` (m; a
    /// periodic image, or no shift), that lie within max(`reach`, their own reach, if given)
    /// of the box [lo, hi]: the walk takes whole leaves, many of whose particles are out of
    /// reach, and one test per candidate here saves one per candidate and particle in the
    /// sums. Branch-free, like [`gather_within`].
    #[allow(clippy::too_many_arguments)]
    fn append_near_box(
        &mut self,
        idx: &[usize],
        x: &[[f64; 3]],
        shift: [f64; 3],
        own_reach: Option<&[f64]>,
        lo: &[f64; 3],
        hi: &[f64; 3],
        reach: f64,
    ) {
        let (start, len) = (self.idx.len(), self.idx.len() + idx.len());
        self.idx.resize(len, 0);
        for col in self.x.iter_mut() {
            col.resize(len, 0.0);
        }
        self.reach.resize(len, 0.0);
        let mut n = start;
        for &j in idx {
            let p = [x[j][0] - shift[0], x[j][1] - shift[1], x[j][2] - shift[2]];
            let rj = own_reach.map_or(0.0, |r| r[j]);
            // n ≤ the candidates seen so far < len: these writes stay in bounds.
            self.idx[n] = j;
            for (col, &pc) in self.x.iter_mut().zip(&p) {
                col[n] = pc;
            }
            self.reach[n] = rj;
            n += within_reach(box_dist2(&p, lo, hi), rj, reach) as usize;
        }
        self.idx.truncate(n);
        for col in self.x.iter_mut() {
            col.truncate(n);
        }
        self.reach.truncate(n);
    }
}

/// Whether a candidate at squared distance `q2` (m²) lies within the larger of its own
/// reach `own` and the particle's `reach` (m): the one test of the neighbour gathers.
/// Reaches are finite and non-negative, so the larger is a plain comparison, not f64::max's
/// NaN handling.
#[inline(always)]
fn within_reach(q2: f64, own: f64, reach: f64) -> bool {
    let r = if own > reach { own } else { reach };
    q2 < r * r
}

/// Into `near` and `d2` (cleared first): the candidates j within max(`reach_i`, j's own
/// reach) of `x_i` (the particle itself among them when a candidate), and their squared
/// distances (tree order). Written without a branch on the distance, which near the
/// kernel's edge is a coin toss the processor would keep mispredicting. Where the processor
/// has AVX2 this runs as [`gather_within_avx2`], with the same result to the bit.
#[inline(always)]
pub(crate) fn gather_within(
    x_i: &[f64; 3],
    reach_i: f64,
    c: &Candidates,
    near: &mut Vec<usize>,
    d2: &mut Vec<f64>,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { gather_within_avx2(x_i, reach_i, c, near, d2) };
    }
    gather_within_portable(x_i, reach_i, c, near, d2);
}

/// [`gather_within`] in plain Rust: the squared distances in a loop the compiler vectorises,
/// then a compaction one candidate at a time.
#[inline(always)]
fn gather_within_portable(
    x_i: &[f64; 3],
    reach_i: f64,
    c: &Candidates,
    near: &mut Vec<usize>,
    d2: &mut Vec<f64>,
) {
    let len = c.idx.len();
    d2.clear();
    d2.extend(
        c.x[0]
            .iter()
            .zip(&c.x[1])
            .zip(&c.x[2])
            .map(|((&x, &y), &z)| {
                (x - x_i[0]).powi(2) + (y - x_i[1]).powi(2) + (z - x_i[2]).powi(2)
            }),
    );
    near.clear();
    near.resize(len, 0);
    let (out, dist, idx, reach) = (&mut near[..], &mut d2[..], &c.idx[..], &c.reach[..]);
    assert!(dist.len() == len && reach.len() == len && idx.len() == len);
    let mut n = 0;
    for k in 0..len {
        // SAFETY: every slice is `len` long (asserted above) and n ≤ k < len, since n grows
        // by at most one per k. Checked indexing here cost five bounds tests per candidate,
        // three quarters of this function's time (perf, 1e5 planet).
        unsafe {
            let q2 = *dist.get_unchecked(k);
            *out.get_unchecked_mut(n) = *idx.get_unchecked(k);
            *dist.get_unchecked_mut(n) = q2;
            n += within_reach(q2, *reach.get_unchecked(k), reach_i) as usize;
        }
    }
    near.truncate(n);
    d2.truncate(n);
}

/// For each mask of four 64-bit lanes (bit l set where lane l is kept), the 32-bit lane
/// indices of `_mm256_permutevar8x32` that move the kept lanes to the front, in order.
#[cfg(target_arch = "x86_64")]
const LEFT_PACK: [[i32; 8]; 16] = {
    let mut table = [[0; 8]; 16];
    let mut mask = 0;
    while mask < 16 {
        let (mut kept, mut lane) = (0, 0);
        while lane < 4 {
            if mask & (1 << lane) != 0 {
                table[mask][2 * kept] = 2 * lane;
                table[mask][2 * kept + 1] = 2 * lane + 1;
                kept += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

/// [`gather_within`] four candidates at a time in AVX2 vectors: their squared distances,
/// the mask of those within reach, and one permutation that packs the kept indices and
/// distances to the front of the output (a left-pack). The one-at-a-time compaction was
/// half of a density row's time on the 1e5 granite planet (`perf annotate`): every particle
/// of a walk group scans the group's whole candidate list. The distances round as the
/// portable path's ((x − x_i)² + (y − y_i)²) + (z − z_i)², and the reach test is its
/// comparison, so the same candidates are kept in the same order. (`std::arch`, not a vector
/// crate: see `gravity`'s near field.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn gather_within_avx2(
    x_i: &[f64; 3],
    reach_i: f64,
    c: &Candidates,
    near: &mut Vec<usize>,
    d2: &mut Vec<f64>,
) {
    use std::arch::x86_64::*;
    const WIDTH: usize = 4;
    let len = c.idx.len();
    assert!(c.x.iter().all(|col| col.len() == len) && c.reach.len() == len);
    near.clear();
    d2.clear();
    near.reserve(len);
    d2.reserve(len);
    let (out, dist) = (near.as_mut_ptr(), d2.as_mut_ptr());
    let centre = x_i.map(|v| _mm256_set1_pd(v));
    let reach = _mm256_set1_pd(reach_i);
    let mut n = 0;
    let mut k = 0;
    while k + WIDTH <= len {
        // SAFETY: the loads read lanes k..k + 4 ≤ len of slices `len` long (asserted); the
        // stores write four lanes from n ≤ k, within the capacity of at least `len` reserved
        // above, and the first n of them are the kept ones.
        unsafe {
            let offset = |axis: usize| {
                let d = _mm256_sub_pd(_mm256_loadu_pd(c.x[axis].as_ptr().add(k)), centre[axis]);
                _mm256_mul_pd(d, d)
            };
            let q2 = _mm256_add_pd(_mm256_add_pd(offset(0), offset(1)), offset(2));
            // max(r_k, r_i) as `within_reach` takes it.
            let r = _mm256_max_pd(_mm256_loadu_pd(c.reach.as_ptr().add(k)), reach);
            let keep = _mm256_cmp_pd::<_CMP_LT_OQ>(q2, _mm256_mul_pd(r, r));
            let mask = _mm256_movemask_pd(keep) as usize;
            let pack = _mm256_loadu_si256(LEFT_PACK[mask].as_ptr().cast());
            let packed_q2 = _mm256_permutevar8x32_ps(_mm256_castpd_ps(q2), pack);
            _mm256_storeu_pd(dist.add(n), _mm256_castps_pd(packed_q2));
            let idx = _mm256_loadu_si256(c.idx.as_ptr().add(k).cast());
            _mm256_storeu_si256(out.add(n).cast(), _mm256_permutevar8x32_epi32(idx, pack));
            n += mask.count_ones() as usize;
        }
        k += WIDTH;
    }
    for k in k..len {
        let q2 = (0..3)
            .map(|axis| (c.x[axis][k] - x_i[axis]).powi(2))
            .fold(0.0, |sum, sq| sum + sq);
        // SAFETY: n ≤ k < len, within the capacity reserved above.
        unsafe {
            *out.add(n) = c.idx[k];
            *dist.add(n) = q2;
        }
        n += within_reach(q2, c.reach[k], reach_i) as usize;
    }
    // SAFETY: the first n lanes of both were written above.
    unsafe {
        near.set_len(n);
        d2.set_len(n);
    }
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Squared distance from `p` to the box [lo, hi] (0 inside).
fn box_dist2(p: &[f64; 3], lo: &[f64; 3], hi: &[f64; 3]) -> f64 {
    (0..3)
        .map(|k| (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0).powi(2))
        .sum()
}

/// Per-thread buffers a per-particle computation may reuse instead of allocating.
#[derive(Default)]
pub(crate) struct Scratch {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub near: Vec<usize>,
    /// The hydro pair loop's neighbour blocks.
    pub pairs: Vec<forces::NeighbourBlock>,
}

/// The support radius of particle at `x` holding exactly `neighbours` particles (itself
/// included): midway between the n-th and (n+1)-th nearest, growing the search from `guess`.
fn support_radius(tree: &Tree, x: &[f64; 3], neighbours: usize, guess: f64) -> f64 {
    let mut radius = guess.max(f64::MIN_POSITIVE);
    let mut d2 = Vec::with_capacity(2 * neighbours);
    loop {
        d2.clear();
        tree.for_each_within(x, radius, |_, q2| d2.push(q2));
        if let Some(h) = midway(&mut d2, neighbours, radius) {
            return h;
        }
        radius *= 1.5;
    }
}

/// Midway between the n-th and (n+1)-th smallest of the squared distances `d2`, if both lie
/// within `radius` (so no closer particle can be missing). `d2` is reordered.
fn midway(d2: &mut [f64], neighbours: usize, radius: f64) -> Option<f64> {
    if d2.len() <= neighbours {
        return None;
    }
    let (_, &mut nth, rest) = d2.select_nth_unstable_by(neighbours - 1, f64::total_cmp);
    let next = rest.iter().copied().fold(f64::INFINITY, f64::min);
    (next < radius * radius).then(|| 0.5 * (nth.sqrt() + next.sqrt()))
}

/// How far the count inside the last support radius may be from the neighbour number for
/// [`midway_near`] to find the n-th and (n+1)-th distances from it.
const NEAR_COUNT: usize = 6;

/// [`midway`] of `d2` (left as it is; `work` is scratch) for a particle whose last support
/// radius was `last` (m). A drift moves few neighbours across it, so the count c of
/// distances inside it is mostly n or within a few of it: then the n-th and (n+1)-th
/// smallest are the largest inside and the smallest outside (c = n), or the (c − n + 1)-th
/// and (c − n)-th largest inside, or the (n − c)-th and (n − c + 1)-th smallest outside.
/// Passes without a branch on the distances replace a selection over them; the values
/// picked are the selection's, so H is the same to the bit. Far from n the selection runs.
fn midway_near(
    d2: &[f64],
    neighbours: usize,
    radius: f64,
    last: f64,
    work: &mut Vec<f64>,
) -> Option<f64> {
    if d2.len() <= neighbours {
        return None;
    }
    let pivot = last * last;
    // One pass: the count inside, the largest inside and the smallest outside.
    let (mut inside, mut largest, mut smallest) = (0usize, f64::NEG_INFINITY, f64::INFINITY);
    for &q2 in d2 {
        let within = q2 < pivot;
        inside += within as usize;
        let below = if within { q2 } else { f64::NEG_INFINITY };
        let above = if within { f64::INFINITY } else { q2 };
        largest = if below > largest { below } else { largest };
        smallest = if above < smallest { above } else { smallest };
    }
    let (nth, next) = if inside == neighbours {
        (largest, smallest)
    } else if inside > neighbours && inside - neighbours < NEAR_COUNT {
        let k = inside - neighbours + 1;
        let inner = d2
            .iter()
            .map(|&q2| if q2 < pivot { q2 } else { f64::NEG_INFINITY });
        let top = extremes(inner, k, f64::NEG_INFINITY, |a, b| a > b);
        (top[k - 1], top[k - 2])
    } else if inside < neighbours && neighbours - inside < NEAR_COUNT {
        let k = neighbours - inside + 1;
        let outer = d2
            .iter()
            .map(|&q2| if q2 < pivot { f64::INFINITY } else { q2 });
        let low = extremes(outer, k, f64::INFINITY, |a, b| a < b);
        (low[k - 2], low[k - 1])
    } else {
        work.clear();
        work.extend_from_slice(d2);
        return midway(work, neighbours, radius);
    };
    (next < radius * radius).then(|| 0.5 * (nth.sqrt() + next.sqrt()))
}

/// The `k` (≤ [`NEAR_COUNT`]) values of `values` that come first by `before` (a strict
/// order), in that order; `none` comes after every value, and stands where fewer than k
/// values come before it.
fn extremes(
    values: impl Iterator<Item = f64>,
    k: usize,
    none: f64,
    before: impl Fn(f64, f64) -> bool,
) -> [f64; NEAR_COUNT] {
    let mut kept = [none; NEAR_COUNT];
    for v in values {
        // Most values come after the k kept: one predictable test each.
        if !before(v, kept[k - 1]) {
            continue;
        }
        let mut at = k - 1;
        while at > 0 && before(v, kept[at - 1]) {
            kept[at] = kept[at - 1];
            at -= 1;
        }
        kept[at] = v;
    }
    kept
}

/// What the density pass reads for every particle.
struct DensityContext<'a> {
    tree: &'a Tree,
    guess_m: &'a [f64],
    neighbours: usize,
    masses_kg: &'a [f64],
    kernel: Kernel,
    surface: Option<&'a SurfaceCorrection>,
    material_ids: Option<&'a [i32]>,
    velocities_m_s: Option<&'a [[f64; 3]]>,
}

/// Particle `i`'s support radius, densities and imbalance, and with `SUPPORT` its support
/// terms (a default row otherwise, which the caller drops). Compiled once more for AVX2,
/// chosen at run time (the same results: see [`crate::gravity`]'s `group_fields`).
#[multiversion(targets("x86_64+avx2+fma"))]
fn density_row<const SUPPORT: bool>(
    ctx: &DensityContext,
    i: usize,
    cands: &Candidates,
    scratch: &mut Scratch,
) -> (DensityRow, SupportRow) {
    let (tree, guess_m, neighbours) = (ctx.tree, ctx.guess_m, ctx.neighbours);
    let (masses_kg, kernel, surface) = (ctx.masses_kg, ctx.kernel, ctx.surface);
    let x = &tree.positions;
    let reach = 1.1 * guess_m[i];
    let Scratch {
        a: d2,
        b: work,
        near,
        ..
    } = scratch;
    // Only candidates within the reach can be among the neighbours (and the midway
    // rule needs the next one inside it too): keep those, so that the selection and
    // the sums see ~1.3 n particles instead of the group's whole candidate list.
    gather_within(&x[i], reach, cands, near, d2);
    let (h, covered) = match midway_near(d2, neighbours, reach, guess_m[i], work) {
        Some(h) => (h, reach),
        // Too few candidates: search this particle alone, wider.
        None => {
            let h = support_radius(tree, &x[i], neighbours, 1.5 * reach);
            gather_from_tree(tree, &x[i], h, near, d2);
            (h, h)
        }
    };
    // The variational force's support radius: the counted one, searched from the midway
    // radius. That start is a function of the positions alone, so a restart finds the same
    // root bit for bit (the last radius would save a Newton step or two, but it depends on
    // the run's history, and a restart recomputes the support terms without it).
    let h = match SUPPORT {
        true => counted_radius(ctx, &x[i], (h, covered), near, d2, work),
        false => h,
    };
    let k = kernel.at_support(h);
    let KernelSums {
        rho,
        f,
        div_v,
        curl_v,
    } = match ctx.velocities_m_s {
        Some(v) => kernel_sums::<true>(ctx, v, i, &k, near, d2),
        None => kernel_sums::<false>(ctx, &[], i, &k, near, d2),
    };

    let f_len = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    let f_imb = f_len / (h * rho);
    let (corrected, fell_back) = match surface {
        Some(s) if s.applies(f_imb) => {
            // f points from the kernel's centre of mass towards the vacuum.
            let n = f.map(|c| c / f_len);
            let within = || near.iter().zip(d2.iter()).filter(|&(_, &q2)| q2 < h * h);
            // Another pass over the neighbours, made only where it is read.
            let top = || {
                within()
                    .map(|(&j, _)| -dot(n, tree.separation(x[i], x[j])))
                    .fold(0.0, f64::max)
                    / h
            };
            match s.estimator {
                SurfaceEstimator::Paper => {
                    let mixed = ctx
                        .material_ids
                        .is_some_and(|m| within().any(|(&j, _)| m[j] != m[i]));
                    let free =
                        !mixed || SurfaceCorrection::reaches_vacuum(top(), masses_kg[i], rho, h);
                    (if free { s.paper(rho, f_imb) } else { rho }, false)
                }
                SurfaceEstimator::Linear => {
                    let l = s.linear(rho, f_imb, top(), masses_kg[i], h);
                    (l.rho_kg_m3, l.fell_back)
                }
            }
        }
        _ => (rho, false),
    };
    let row = DensityRow {
        h,
        rho,
        corrected,
        f_imb,
        fell_back,
        div_v,
        curl_v,
    };
    if !SUPPORT {
        return (row, SupportRow::default());
    }
    let nb = variational::Neighbourhood {
        near,
        d2,
        tree,
        masses_kg,
        kernel: &k,
        h,
        i,
        rho,
        corrected,
        f,
        f_imb,
    };
    (row, variational::support_row(&nb, surface))
}

/// What [`kernel_sums`] sums over a particle's neighbours.
struct KernelSums {
    /// ρ_i = Σ_j m_j W(r_ij, H_i) (kg/m³).
    rho: f64,
    /// Σ_j m_j W r_ij (kg/m²), whose length over H ρ is the kernel imbalance of eq. 4.
    f: [f64; 3],
    /// The Balsara switch's velocity divergence and curl before the division by the density
    /// the EOS reads: Σ_j −m_j (v_i − v_j)·r_ij W'/r and |Σ_j −m_j (v_i − v_j) × r_ij W'/r|
    /// (kg m⁻³ s⁻¹, [`VelocitySums`]); zero without `VELOCITIES`.
    div_v: f64,
    curl_v: f64,
}

/// Particle i's density and imbalance sums over `near` (squared distances `d2`: every
/// particle within its support `k`, and maybe more, in the order of the group's candidates)
/// and, with `VELOCITIES`, the Balsara switch's sums over the velocities `v` in the same
/// pass, which shares each pair's separation and distance. Every entry is summed, not only
/// those inside H: W and W' are exactly zero from H on, so the sums are the same to the bit,
/// without a branch at the kernel's edge (a coin toss for the ~quarter of the near list
/// that lies between H and the reach). The particle itself (r = 0) adds nothing to the
/// velocity sums: its v_ij is zero, and W'/r is taken as 0 there. Inlined into
/// [`density_row`], so that it is compiled for AVX2 with it.
#[inline(always)]
fn kernel_sums<const VELOCITIES: bool>(
    ctx: &DensityContext,
    v: &[[f64; 3]],
    i: usize,
    k: &crate::kernel::ScaledKernel,
    near: &[usize],
    d2: &[f64],
) -> KernelSums {
    let (x, m) = (&ctx.tree.positions, ctx.masses_kg);
    let (mut rho, mut f) = (0.0, [0.0; 3]);
    let (mut div, mut curl) = (0.0, [0.0; 3]);
    for (&j, &q2) in near.iter().zip(d2) {
        let r = q2.sqrt();
        let w = m[j] * k.w(r);
        rho += w;
        let rij = ctx.tree.separation(x[i], x[j]);
        for c in 0..3 {
            f[c] += rij[c] * w;
        }
        if VELOCITIES {
            let vij = sub(v[i], v[j]);
            let dw = k.dw_dr(r);
            let g = if q2 > 0.0 { dw / r } else { 0.0 };
            div -= m[j] * g * dot(vij, rij);
            curl[0] -= m[j] * g * (vij[1] * rij[2] - vij[2] * rij[1]);
            curl[1] -= m[j] * g * (vij[2] * rij[0] - vij[0] * rij[2]);
            curl[2] -= m[j] * g * (vij[0] * rij[1] - vij[1] * rij[0]);
        }
    }
    KernelSums {
        rho,
        f,
        div_v: div,
        curl_v: dot(curl, curl).sqrt(),
    }
}

/// Into `near` and `d2`: the particles within `radius` of `x_i` and their squared distances,
/// by a walk of the whole tree (for the rare particle its group's candidates do not cover).
fn gather_from_tree(
    tree: &Tree,
    x_i: &[f64; 3],
    radius: f64,
    near: &mut Vec<usize>,
    d2: &mut Vec<f64>,
) {
    near.clear();
    d2.clear();
    // The tree's own distances (through a periodic box's faces too), in its walk's order.
    tree.for_each_within(x_i, radius, |j, q2| {
        near.push(j);
        d2.push(q2);
    });
}

/// The counted support radius ([`variational::counted_support_radius`]) of the particle at
/// `x_i`, from the midway radius `h`, with `near` and `d2` holding every particle within
/// `covered` of it (widened from the tree where the count needs more); `radii` is scratch.
fn counted_radius(
    ctx: &DensityContext,
    x_i: &[f64; 3],
    (h, mut covered): (f64, f64),
    near: &mut Vec<usize>,
    d2: &mut Vec<f64>,
    radii: &mut Vec<f64>,
) -> f64 {
    let (kernel, n) = (ctx.kernel, ctx.neighbours);
    loop {
        if let Some(h) = variational::counted_support_radius(kernel, d2, n, h, covered, radii) {
            return h;
        }
        covered *= 1.5;
        gather_from_tree(ctx.tree, x_i, covered, near, d2);
    }
}

/// Support radii, densities and imbalances of every particle (tree order), from one walk.
#[derive(Debug, Clone)]
pub struct Densities {
    /// Kernel support radius H_i with exactly the neighbour number inside (m); with the
    /// support terms, the counted radius.
    pub h_m: Vec<f64>,
    /// ρ_i = Σ_j m_j W(r_ij, H_i), self term included (kg/m³), eq. 7.
    pub rho_kg_m3: Vec<f64>,
    /// The free-surface-corrected density (kg/m³), by `surface`'s estimator.
    pub rho_corrected_kg_m3: Vec<f64>,
    /// The kernel imbalance f_imb of eq. 4.
    pub f_imb: Vec<f64>,
    /// Particles whose linear surface estimate fell back to the uniform one
    /// ([`surface::LinearSurface::fell_back`]).
    pub surface_fallbacks: usize,
    /// The variational force's α, ∂ρ_c/∂H·η and βf̂, when asked for.
    pub support: Option<SupportTerms>,
    /// The velocity divergence and curl sums of the Balsara switch, when asked for.
    pub velocity: Option<VelocitySums>,
}

/// Each particle's SPH velocity divergence and curl over its own kernel, times its density
/// (kg m⁻³ s⁻¹, tree order): the Balsara switch divides them by the density the EOS reads
/// ([`forces::balsara_factor`]). They come out of the density pass's rows, whose neighbours
/// they are, so that the switch costs no walk of its own.
#[derive(Debug, Clone)]
pub struct VelocitySums {
    /// −ρ ∇·v = Σ_j m_j (v_i − v_j)·r_ij W'(r_ij, H_i)/r_ij.
    pub divergence: Vec<f64>,
    /// ρ |∇×v| = |Σ_j m_j (v_i − v_j) × r_ij W'(r_ij, H_i)/r_ij|.
    pub curl: Vec<f64>,
}

/// Solves each particle's support radius H_i (exactly `neighbours` particles inside, the
/// particle counted; searching from `guess_m`; with the support terms, the counted radius
/// of [`variational::counted_support_radius`] instead) and sums its density and kernel
/// imbalance over the same candidates, in one walk per leaf (tree order throughout).
/// Without a `surface` correction the corrected density is the plain one and no estimator
/// runs.
pub fn smoothing_lengths_and_densities(
    tree: &Tree,
    guess_m: &[f64],
    neighbours: usize,
    masses_kg: &[f64],
    kernel: Kernel,
    options: DensityOptions,
) -> Densities {
    let DensityOptions {
        surface,
        active,
        support_terms,
        material_ids,
        velocities_m_s,
    } = options;
    let x = &tree.positions;
    assert!(
        x.len() > neighbours,
        "more particles than neighbours are needed"
    );
    let ctx = DensityContext {
        tree,
        guess_m,
        neighbours,
        masses_kg,
        kernel,
        surface,
        material_ids,
        velocities_m_s,
    };
    let reach = |i: usize| 1.1 * guess_m[i];
    // Two monomorphised passes: classic SPH's rows carry no support terms.
    let (rows, support): (Vec<DensityRow>, Option<Vec<SupportRow>>) = match support_terms {
        false => (
            per_group(tree, reach, None, active, |i, c, s| {
                density_row::<false>(&ctx, i, c, s).0
            }),
            None,
        ),
        true => {
            let both: Vec<(DensityRow, SupportRow)> =
                per_group(tree, reach, None, active, |i, c, s| {
                    density_row::<true>(&ctx, i, c, s)
                });
            let (rows, support) = both.into_iter().unzip();
            (rows, Some(support))
        }
    };
    Densities {
        h_m: rows.iter().map(|r| r.h).collect(),
        rho_kg_m3: rows.iter().map(|r| r.rho).collect(),
        rho_corrected_kg_m3: rows.iter().map(|r| r.corrected).collect(),
        f_imb: rows.iter().map(|r| r.f_imb).collect(),
        surface_fallbacks: rows.iter().filter(|r| r.fell_back).count(),
        support: support.map(|rows| SupportTerms::from_rows(rows.into_iter())),
        velocity: velocities_m_s.map(|_| VelocitySums {
            divergence: rows.iter().map(|r| r.div_v).collect(),
            curl: rows.iter().map(|r| r.curl_v).collect(),
        }),
    }
}

/// What the density pass computes besides the support radii and densities.
#[derive(Debug, Clone, Copy, Default)]
pub struct DensityOptions<'a> {
    /// The free-surface correction; `None`: the corrected density is the plain one.
    pub surface: Option<&'a SurfaceCorrection>,
    /// Only these particles (block time steps); `None`: all.
    pub active: Option<&'a [bool]>,
    /// The support terms of the variational pressure force ([`variational`]), on its
    /// counted support radius.
    pub support_terms: bool,
    /// Each particle's material (tree order), so that the paper's correction is not applied
    /// at an interface between two ([`SurfaceCorrection::reaches_vacuum`]); `None`: one
    /// material.
    pub material_ids: Option<&'a [i32]>,
    /// The velocities (m/s, tree order) of the Balsara switch's divergence and curl
    /// ([`VelocitySums`]); `None`: not computed.
    pub velocities_m_s: Option<&'a [[f64; 3]]>,
}

/// One particle's results of the density pass.
#[derive(Debug, Clone, Copy, Default)]
struct DensityRow {
    h: f64,
    rho: f64,
    corrected: f64,
    f_imb: f64,
    fell_back: bool,
    /// [`VelocitySums`]' two sums (0 where not asked for).
    div_v: f64,
    curl_v: f64,
}

/// Gather densities with `neighbours` particles (the particle itself included) inside each
/// support radius, corrected at free surfaces by `estimator` (with `None` no correction runs
/// and the corrected density is the plain one) and aware of the interfaces between the
/// particles' `material_ids` (`None`: one material): the estimator `gi ic-quality` uses.
pub fn gather_density(
    positions_m: &[[f64; 3]],
    masses_kg: &[f64],
    material_ids: Option<&[i32]>,
    kernel: Kernel,
    neighbours: usize,
    estimator: Option<SurfaceEstimator>,
) -> DensityEstimate {
    let mut tree = Tree::build(positions_m);
    let masses = permute(masses_kg, &tree.order);
    let materials = material_ids.map(|m| permute(m, &tree.order));
    let order = tree.order.clone();
    // From here on every index is a tree index (positions and masses in tree order).
    tree.adopt_order();
    // A first guess from the mean density of the whole set is enough: the search grows.
    let guess = {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in positions_m {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let volume: f64 = (0..3).map(|k| (hi[k] - lo[k]).max(1e-30)).product();
        (volume * neighbours as f64 / positions_m.len() as f64).cbrt() * 0.5
    };
    let d = smoothing_lengths_and_densities(
        &tree,
        &vec![guess; positions_m.len()],
        neighbours,
        &masses,
        kernel,
        DensityOptions {
            surface: estimator
                .map(|e| SurfaceCorrection::new(kernel, e))
                .as_ref(),
            material_ids: materials.as_deref(),
            ..DensityOptions::default()
        },
    );
    // Back to the caller's order.
    let back = |v: Vec<f64>| {
        let mut out = vec![0.0; v.len()];
        for (s, &i) in order.iter().enumerate() {
            out[i] = v[s];
        }
        out
    };
    DensityEstimate {
        rho_kg_m3: back(d.rho_kg_m3),
        rho_corrected_kg_m3: back(d.rho_corrected_kg_m3),
        h_m: back(d.h_m),
        f_imb: back(d.f_imb),
        surface_fallbacks: d.surface_fallbacks,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn midway_from_the_last_radius_is_the_selections_to_the_bit() {
        // 104 distances, a few of them equal, as a particle's 1.1 H reach holds, and last
        // radii that put the count inside from far below to far above the neighbour number.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut d2: Vec<f64> = (0..104).map(|_| 1.21 * uniform().cbrt().powi(2)).collect();
        d2[7] = d2[3];
        d2[50] = 0.0;
        let n = 80;
        let mut sorted = d2.clone();
        sorted.sort_by(f64::total_cmp);
        let mut work = Vec::new();
        let mut branches = [false; 3];
        for c in 60..100 {
            // A last radius with exactly c distances inside.
            let last = 0.5 * (sorted[c - 1].sqrt() + sorted[c].sqrt());
            let fast = midway_near(&d2, n, 1.1, last, &mut work);
            let slow = midway(&mut d2.clone(), n, 1.1);
            assert_eq!(fast.map(f64::to_bits), slow.map(f64::to_bits), "{c} inside");
            let off = c.abs_diff(n);
            branches[usize::from(off < NEAR_COUNT) + usize::from(c > n && off < NEAR_COUNT)] = true;
        }
        assert_eq!(branches, [true; 3], "every path taken");
        assert!(midway_near(&d2[..80], n, 1.1, 1.0, &mut work).is_none());
        // The (n+1)-th beyond the reach: no radius.
        let short = sorted[n].sqrt() * (1.0 - 1e-12);
        assert!(midway_near(&d2, n, short, 1.0, &mut work).is_none());
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx2_gather_is_the_portable_one_to_the_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("SKIPPED: this processor has no AVX2, so only the portable path runs");
            return;
        }
        // Candidates on a spiral about the particle, some with reaches of their own, one
        // exactly at the particle's reach (kept only strictly inside), and list lengths that
        // leave every remainder of four.
        let x_i = [0.25, -0.5, 1.0];
        for len in [0, 3, 4, 37, 203] {
            let mut c = Candidates::default();
            for k in 0..len {
                let (r, t) = (0.02 * k as f64, 0.9 * k as f64);
                let p = [r * t.cos(), r * t.sin(), 0.5 * r * (1.7 * t).sin()];
                c.idx.push(1000 + 7 * k);
                for (col, (&pc, &xc)) in c.x.iter_mut().zip(p.iter().zip(&x_i)) {
                    col.push(xc + pc);
                }
                c.reach.push(if k % 5 == 0 { 3.0 } else { 0.0 });
            }
            if len > 11 {
                c.x[0][11] = x_i[0] + 1.5;
                c.x[1][11] = x_i[1];
                c.x[2][11] = x_i[2];
            }
            let (mut near_fast, mut d2_fast) = (vec![5; 3], vec![1.0; 7]);
            let (mut near, mut d2) = (Vec::new(), Vec::new());
            // SAFETY: the processor has AVX2, checked above.
            unsafe { gather_within_avx2(&x_i, 1.5, &c, &mut near_fast, &mut d2_fast) };
            gather_within_portable(&x_i, 1.5, &c, &mut near, &mut d2);
            assert_eq!(near_fast, near, "{len} candidates");
            assert_eq!(
                d2_fast.iter().map(|q| q.to_bits()).collect::<Vec<_>>(),
                d2.iter().map(|q| q.to_bits()).collect::<Vec<_>>()
            );
            if len > 100 {
                assert!(
                    near.len() > 20 && near.len() < len - 20,
                    "{} kept",
                    near.len()
                );
                assert!(!near.contains(&1077), "the candidate at the reach is kept");
            }
        }
    }
}
