//! Equation-of-state tables in the SESAME-style text format that SWIFT's planetary EOS and WoMa
//! read (ANEOS forsterite, iron and Fe85Si15 of Stewart et al., SESAME iron, basalt and water,
//! Senft & Stewart water, AQUA, …), and interpolation on them.
//!
//! The format: header lines starting with `#` (the first names the material), then the version
//! date (YYYYMMDD), `num_rho num_T`, the densities (kg/m³), the temperatures (K), and for each
//! temperature, for each density, `u P c s` (J/kg, Pa, m/s, J/K/kg).
//!
//! Lookups from (ρ, u), as the simulator needs them, interpolate each density row of the grid
//! linearly in u (u increases with T along a row), then linearly in ln ρ between the two rows
//! that bracket ρ. The inverses u(ρ, T) and u(ρ, s) solve that same forward interpolation by
//! bisection, so T(ρ, u(ρ, T)) = T to round-off. States off the grid take the value at its edge
//! and say so ([`OffGrid`]), so the caller can count them: nothing is clamped silently.
//!
//! Two repairs are made on reading, and counted in [`TableRepairs`]: a first density or
//! temperature node of 0 (SESAME tables start at ρ = 0, T = 0, where ln ρ is undefined) is
//! dropped with its row or column, and along each density row u and s are made non-decreasing
//! in T (some tables dip very slightly at the lowest temperatures, which would make u → T
//! ambiguous), by lowering the colder node to the hotter one's value as SWIFT does.

use std::path::Path;

/// A table in memory, on its (ρ, T) grid, by density row (node index `i_rho * num_t + i_t`):
/// each node's u on its own, which a lookup searches (eight nodes a cache line), and its P, c
/// and s together, which a lookup then reads; [`EnergyIndex`] finds the node without a binary
/// search over the row.
#[derive(Debug, Clone, PartialEq)]
pub struct SesameTable {
    /// The material named in the header's first line (e.g. "ANEOS forsterite").
    pub material: String,
    /// The table's version date (YYYYMMDD).
    pub version_date: u32,
    rho: Vec<f64>,
    ln_rho: Vec<f64>,
    density_index: DensityIndex,
    t: Vec<f64>,
    /// 1 / (ln ρ_{i+1} − ln ρ_i) of each density node but the last: the interpolation weight
    /// without a division.
    inverse_ln_rho_spacing: Vec<f64>,
    /// u (J/kg) of each node.
    energies: Vec<f64>,
    /// `[P, c, s]` of each node.
    values: Vec<[f64; 3]>,
    index: EnergyIndex,
    /// What reading changed, and how often.
    pub repairs: TableRepairs,
}

/// For each density row, its nodes bucketed by the leading bits of u − u_min + 1 (J/kg): its
/// exponent and seven mantissa bits, 128 buckets an octave. A node's bucket is computed as a
/// lookup computes u's, so the last node at or below u is the last node of an earlier bucket
/// or one of the nodes in u's own bucket, and nothing else: a bucket of up to
/// [`SCAN_WINDOW`] nodes is settled without a branch (nine in ten of the bench's ANEOS
/// forsterite mantle states), a fuller one bisected. A row's nodes crowd where u barely changes
/// with T (ANEOS forsterite has ~190 nodes in one quarter-octave of u).
#[derive(Debug, Clone, PartialEq)]
struct EnergyIndex {
    /// Per density row, what a lookup needs before it reads the row.
    rows: Vec<RowBuckets>,
    /// Per bucket, and one past each row's last: how many of the row's nodes lie in earlier
    /// buckets.
    before: Vec<u32>,
}

/// One density row's entry in an [`EnergyIndex`], read with one load.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RowBuckets {
    /// The row's lowest and highest u (J/kg).
    lo: f64,
    hi: f64,
    /// Where the row's buckets start in `before`.
    at: u32,
    /// The row's last bucket (that of `hi`).
    last: u32,
}

/// Mantissa bits below the exponent that a bucket key keeps.
const BUCKET_SHIFT: u32 = 52 - 7;

/// Nodes of u's own bucket compared without a branch; a bucket with more is bisected.
const SCAN_WINDOW: usize = 2;

/// The bucket of energy u on a row starting at `lo`: the exponent and leading mantissa bits of
/// u − lo + 1 ≥ 1, counted from those of 1. Non-decreasing in u, as every rounded step is.
fn bucket(u: f64, lo: f64) -> u32 {
    let key = |v: f64| (v.to_bits() >> BUCKET_SHIFT) as u32;
    key(u - lo + 1.0).saturating_sub(key(1.0))
}

impl EnergyIndex {
    fn new(energies: &[f64], nt: usize) -> Self {
        let mut rows = Vec::with_capacity(energies.len() / nt);
        let mut before = Vec::new();
        for row in energies.chunks(nt) {
            let (lo, hi) = (row[0], row[nt - 1]);
            let last = bucket(hi, lo);
            rows.push(RowBuckets {
                lo,
                hi,
                at: before.len() as u32,
                last,
            });
            let mut j = 0usize;
            for k in 0..=last + 1 {
                while j < nt && bucket(row[j], lo) < k {
                    j += 1;
                }
                before.push(j as u32);
            }
        }
        EnergyIndex { rows, before }
    }

    /// The last node of the row of energies `e`, indexed by `row`, with u_j ≤ u, for u
    /// strictly inside the row's range.
    #[inline]
    fn last_at_or_below(&self, row: RowBuckets, e: &[f64], u: f64) -> usize {
        let b = (row.at + bucket(u, row.lo).min(row.last)) as usize;
        let (first, end) = (self.before[b] as usize, self.before[b + 1] as usize);
        // The nodes before `first` are below u, those from `end` on above it (a node at or
        // below u has a bucket at or below u's), so comparing one of them as well changes
        // nothing; node 0 is below u, so `first + count` ≥ 1.
        let count = if end - first <= SCAN_WINDOW {
            let last_node = e.len() - 1;
            (0..SCAN_WINDOW).fold(0, |n, k| {
                n + usize::from(e[(first + k).min(last_node)] <= u)
            })
        } else {
            e[first..end].partition_point(|&x| x <= u)
        };
        first + count - 1
    }
}

/// The density node at or below a ρ, from bins keyed like [`bucket`]s on ρ's own bits (its
/// exponent and leading mantissa bits), fine enough that a bin holds at most one node (up to
/// [`MAX_DENSITY_BINS`]): a lookup settles its node with one comparison and no branch, and
/// needs no logarithm before it reads the table (ln ρ is only the interpolation weight).
#[derive(Debug, Clone, PartialEq)]
struct DensityIndex {
    /// Mantissa bits below the exponent that a key drops.
    shift: u32,
    /// The key of the lowest node.
    first_key: u64,
    /// Per bin: the last node at or below the bin's lower bound.
    first: Vec<u32>,
}

impl DensityIndex {
    fn new(rho: &[f64]) -> Self {
        let n = rho.len();
        // A bin spans a ratio of at most 1 + 2^-(52 - shift); the nodes' narrowest ratio is
        // more than that, so no bin holds two, unless that would take too many bins.
        let narrowest = rho
            .windows(2)
            .map(|w| w[1] / w[0] - 1.0)
            .fold(f64::INFINITY, f64::min);
        let key = |v: f64, shift: u32| v.to_bits() >> shift;
        let bins = |shift: u32| (key(rho[n - 1], shift) - key(rho[0], shift) + 1) as usize;
        let mut shift = (52 - (2.0 / narrowest).log2().ceil().clamp(0.0, 52.0) as u32).max(1);
        while shift < 52 && bins(shift) > MAX_DENSITY_BINS {
            shift += 1;
        }
        let first_key = key(rho[0], shift);
        let mut i = 0;
        let first = (0..bins(shift) as u64)
            .map(|b| {
                let bound = f64::from_bits((first_key + b) << shift);
                while i + 2 < n && rho[i + 1] <= bound {
                    i += 1;
                }
                i as u32
            })
            .collect();
        DensityIndex {
            shift,
            first_key,
            first,
        }
    }

    /// The last node at or below ρ, for ρ strictly inside the axis.
    #[inline]
    fn lower(&self, rho_axis: &[f64], rho: f64) -> usize {
        let b = ((rho.to_bits() >> self.shift) - self.first_key) as usize;
        let mut i = self.first[b.min(self.first.len() - 1)] as usize;
        // The bin's lower bound is exact and at or below ρ; past it, the bin holds at most one
        // node.
        i += usize::from(rho_axis[i + 1] <= rho);
        // Only where the axis's ratios are narrower than MAX_DENSITY_BINS allows.
        while rho_axis[i + 1] <= rho {
            i += 1;
        }
        i
    }
}

/// Most bins of a [`DensityIndex`] (256 kB of indices, so that scattered lookups find them in
/// cache).
const MAX_DENSITY_BINS: usize = 1 << 16;

/// The changes made to a table on reading (see the module doc).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TableRepairs {
    /// A first density node of 0 kg/m³ was dropped with its row.
    pub zero_density_node_dropped: bool,
    /// A first temperature node of 0 K was dropped with its column.
    pub zero_temperature_node_dropped: bool,
    /// Nodes whose u was lowered to keep u non-decreasing in T along its density row.
    pub energy_nodes_lowered: usize,
    /// Nodes whose s was lowered to keep s non-decreasing in T along its density row.
    pub entropy_nodes_lowered: usize,
}

/// Which side of the grid a state fell off, per axis; `None` where it was inside.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OffGrid {
    /// The density was below (`Some(false)`) or above (`Some(true)`) the grid.
    pub density_above: Option<bool>,
    /// The energy (or temperature, or entropy, for the inverses) was below (`Some(false)`) or
    /// above (`Some(true)`) the bracketing density rows' range.
    pub energy_above: Option<bool>,
}

impl OffGrid {
    /// True when the state lay outside the grid on either axis.
    pub fn any(&self) -> bool {
        self.density_above.is_some() || self.energy_above.is_some()
    }
}

/// The table's state at one (ρ, u).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableState {
    /// Pressure (Pa), as tabulated (it may be negative where the table has tension).
    pub pressure_pa: f64,
    /// Sound speed (m/s), as tabulated.
    pub sound_speed_m_s: f64,
    /// Temperature (K).
    pub temperature_k: f64,
    /// Specific entropy (J/K/kg).
    pub entropy_j_kg_k: f64,
    /// Whether, and where, the state was outside the grid (values are then the edge's).
    pub off_grid: OffGrid,
}

/// A quantity of the table's interpolation at one (ρ, u) with its partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gradient {
    pub value: f64,
    /// ∂/∂ρ at constant u (per kg/m³).
    pub d_rho: f64,
    /// ∂/∂u at constant ρ (per J/kg).
    pub d_u: f64,
}

impl Gradient {
    /// (∂u/∂ρ) along the quantity's level set through the state: −(∂/∂ρ)/(∂/∂u).
    pub fn level_slope(&self) -> f64 {
        -self.d_rho / self.d_u
    }
}

/// P (Pa), T (K) and s (J/K/kg) of the interpolation at one (ρ, u), with their derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableGradients {
    pub pressure: Gradient,
    pub temperature: Gradient,
    pub entropy: Gradient,
}

/// One grid node's tabulated values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableNode {
    pub density_kg_m3: f64,
    pub temperature_k: f64,
    pub energy_j_kg: f64,
    pub pressure_pa: f64,
    pub sound_speed_m_s: f64,
    pub entropy_j_kg_k: f64,
}

/// A table that could not be read, naming the file and what is wrong.
#[derive(Debug, thiserror::Error)]
#[error("EOS table {path}: {message}")]
pub struct TableError {
    pub path: String,
    pub message: String,
}

/// The largest grid dimension accepted: far above any published table (ANEOS: 860 × 744), and
/// small enough that a damaged header cannot size an allocation.
const MAX_AXIS_NODES: usize = 100_000;

/// Where x lies on an increasing sequence of `n` nodes (`(first, last)` the first and last):
/// the lower node of its interval, the linear weight of the upper node, and which side it fell
/// off (weight 0 or 1 at the edge). Inside, `lower()` finds the last node at or below x and
/// `weight(i)` is (x − x_i) / (x_{i+1} − x_i), 0 on the node itself.
#[inline]
fn locate(
    n: usize,
    (first, last): (f64, f64),
    x: f64,
    lower: impl FnOnce() -> usize,
    weight: impl FnOnce(usize) -> f64,
) -> (usize, f64, Option<bool>) {
    if x.is_nan() || x <= first {
        return (0, 0.0, (x < first || x.is_nan()).then_some(false));
    }
    if x >= last {
        return (n - 2, 1.0, (x > last).then_some(true));
    }
    let i = lower();
    (i, weight(i), None)
}

/// The largest z = (ρ − ρ_i)/(ρ + ρ_i) for which [`ln_ratio_series`] is exact to round-off
/// (ρ/ρ_i up to 1.062; ANEOS forsterite steps by at most 1.025 above 400 kg/m³).
const SERIES_LN_MAX_Z: f64 = 0.03;

/// ln(ρ/ρ_i) = 2 artanh z for z = (ρ − ρ_i)/(ρ + ρ_i), by the series 2 (z + z³/3 + … + z⁹/9).
/// For |z| ≤ [`SERIES_LN_MAX_Z`] the first term left out, z¹¹/11, is below 6e-17 of the sum:
/// round-off, in five multiply-adds and one division (ρ's own ln, a call into libm, is a
/// tenth of a lookup's instructions).
#[inline]
fn ln_ratio_series(z: f64) -> f64 {
    let z2 = z * z;
    2.0 * z * (1.0 + z2 * (1.0 / 3.0 + z2 * (1.0 / 5.0 + z2 * (1.0 / 7.0 + z2 * (1.0 / 9.0)))))
}

/// Linear interpolation, exact at both ends (w = 0 gives a, w = 1 gives b).
#[inline]
fn lerp(a: f64, b: f64, w: f64) -> f64 {
    (1.0 - w) * a + w * b
}

impl SesameTable {
    /// Reads a table file. Errors name the file and the value that could not be read.
    pub fn read(path: &Path) -> Result<Self, TableError> {
        let text = std::fs::read_to_string(path).map_err(|e| TableError {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text).map_err(|message| TableError {
            path: path.display().to_string(),
            message,
        })
    }

    /// Parses the text of a table (see the module doc for the layout).
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut material = String::new();
        let mut body_start = 0;
        for line in text.split_inclusive('\n') {
            let trimmed = line.trim_start();
            if !trimmed.starts_with('#') && !trimmed.is_empty() {
                break;
            }
            if material.is_empty() {
                if let Some(name) = trimmed.strip_prefix("# Material") {
                    material = name.trim().to_string();
                }
            }
            body_start += line.len();
        }
        let body = &text[body_start..];
        let mut tokens = body.split_ascii_whitespace();
        let mut next = |what: &dyn Fn() -> String| -> Result<&str, String> {
            tokens
                .next()
                .ok_or_else(|| format!("the file ends before {}", what()))
        };
        let version_date: u32 = next(&|| "the version date".into())?
            .parse()
            .map_err(|e| format!("version date: {e}"))?;
        let num = |s: &str, what: &str| -> Result<usize, String> {
            let n: usize = s.parse().map_err(|e| format!("{what}: {e}"))?;
            if !(2..=MAX_AXIS_NODES).contains(&n) {
                return Err(format!("{what} is {n}; it must be 2 to {MAX_AXIS_NODES}"));
            }
            Ok(n)
        };
        let num_rho = num(next(&|| "num_rho".into())?, "num_rho")?;
        let num_t = num(next(&|| "num_T".into())?, "num_T")?;
        // Every number takes at least two bytes (a digit and a separator), so a header that
        // promises more values than the file can hold is refused before anything is allocated.
        let values = num_rho + num_t + 4 * num_rho * num_t;
        if values > body.len() / 2 + 1 {
            return Err(format!(
                "num_rho × num_T = {num_rho} × {num_t} needs {values} values, more than the \
                 file's {} bytes can hold",
                body.len()
            ));
        }
        let mut read_f64 = |what: &dyn Fn() -> String| -> Result<f64, String> {
            let s = next(what)?;
            s.parse::<f64>()
                .map_err(|e| format!("{}: '{s}': {e}", what()))
                .and_then(|v| {
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(format!("{} is {v}", what()))
                    }
                })
        };
        let rho = (0..num_rho)
            .map(|i| read_f64(&|| format!("density {i}")))
            .collect::<Result<Vec<_>, _>>()?;
        let t = (0..num_t)
            .map(|j| read_f64(&|| format!("temperature {j}")))
            .collect::<Result<Vec<_>, _>>()?;
        let mut grid = [
            vec![0.0; num_rho * num_t],
            vec![0.0; num_rho * num_t],
            vec![0.0; num_rho * num_t],
            vec![0.0; num_rho * num_t],
        ];
        const NAMES: [&str; 4] = ["u", "P", "c", "s"];
        for j in 0..num_t {
            for i in 0..num_rho {
                for (k, field) in grid.iter_mut().enumerate() {
                    field[i * num_t + j] = read_f64(&|| {
                        format!("{} at density node {i}, temperature node {j}", NAMES[k])
                    })?;
                }
            }
        }
        let [u, p, c, s] = grid;
        Self::from_grid(material, version_date, rho, t, [u, p, c, s])
    }

    /// Builds a table from its axes and node values (`[u, P, c, s]`, each indexed
    /// `i_rho * t.len() + i_t`), checking the axes and making the repairs of the module doc.
    pub fn from_grid(
        material: String,
        version_date: u32,
        mut rho: Vec<f64>,
        mut t: Vec<f64>,
        [mut u, mut p, mut c, mut s]: [Vec<f64>; 4],
    ) -> Result<Self, String> {
        if rho.len() < 2 || t.len() < 2 {
            return Err(format!(
                "{} × {} grid: each axis needs at least two nodes",
                rho.len(),
                t.len()
            ));
        }
        let n = rho.len() * t.len();
        if [&u, &p, &c, &s].iter().any(|f| f.len() != n) {
            return Err(format!(
                "{} × {} grid needs {n} values per field",
                rho.len(),
                t.len()
            ));
        }
        let mut repairs = TableRepairs::default();
        if rho.first().is_some_and(|&r| r <= 0.0) && rho.len() > 2 {
            let nt = t.len();
            rho.remove(0);
            for f in [&mut u, &mut p, &mut c, &mut s] {
                f.drain(..nt);
            }
            repairs.zero_density_node_dropped = true;
        }
        if t.first().is_some_and(|&x| x <= 0.0) && t.len() > 2 {
            let nt = t.len();
            t.remove(0);
            for f in [&mut u, &mut p, &mut c, &mut s] {
                *f = f
                    .chunks(nt)
                    .flat_map(|row| row[1..].iter().copied())
                    .collect();
            }
            repairs.zero_temperature_node_dropped = true;
        }
        for (axis, name, unit) in [(&rho, "density", "kg/m³"), (&t, "temperature", "K")] {
            let increasing =
                |w: &[f64]| w[1].partial_cmp(&w[0]) == Some(std::cmp::Ordering::Greater);
            if let Some(w) = axis.windows(2).position(|w| !increasing(w)) {
                return Err(format!(
                    "{name} nodes must increase: node {} is {} {unit}, node {} is {} {unit}",
                    w,
                    axis[w],
                    w + 1,
                    axis[w + 1]
                ));
            }
            if axis[0] <= 0.0 {
                return Err(format!(
                    "{name} nodes must be positive after the first: {} {unit}",
                    axis[0]
                ));
            }
        }
        let nt = t.len();
        for (field, count) in [
            (&mut u, &mut repairs.energy_nodes_lowered),
            (&mut s, &mut repairs.entropy_nodes_lowered),
        ] {
            for row in field.chunks_mut(nt) {
                for j in (1..nt).rev() {
                    if row[j - 1] > row[j] {
                        row[j - 1] = row[j];
                        *count += 1;
                    }
                }
            }
        }
        let ln_rho: Vec<f64> = rho.iter().map(|r| r.ln()).collect();
        let inverse_ln_rho_spacing = ln_rho.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        let density_index = DensityIndex::new(&rho);
        let values: Vec<[f64; 3]> = (0..u.len()).map(|k| [p[k], c[k], s[k]]).collect();
        let index = EnergyIndex::new(&u, nt);
        Ok(SesameTable {
            material,
            version_date,
            rho,
            ln_rho,
            inverse_ln_rho_spacing,
            density_index,
            t,
            energies: u,
            values,
            index,
            repairs,
        })
    }

    /// Grid dimensions (densities, temperatures).
    pub fn dims(&self) -> (usize, usize) {
        (self.rho.len(), self.t.len())
    }

    /// The density axis (kg/m³).
    pub fn densities_kg_m3(&self) -> &[f64] {
        &self.rho
    }

    /// The temperature axis (K).
    pub fn temperatures_k(&self) -> &[f64] {
        &self.t
    }

    /// One node's values (after the reading repairs).
    pub fn node(&self, i_rho: usize, i_t: usize) -> TableNode {
        let k = i_rho * self.t.len() + i_t;
        let (u, [p, c, s]) = (self.energies[k], self.values[k]);
        TableNode {
            density_kg_m3: self.rho[i_rho],
            temperature_k: self.t[i_t],
            energy_j_kg: u,
            pressure_pa: p,
            sound_speed_m_s: c,
            entropy_j_kg_k: s,
        }
    }

    /// The energies of density row `i_rho`, coldest first.
    #[inline]
    fn row_energies(&self, i_rho: usize) -> &[f64] {
        let nt = self.t.len();
        &self.energies[i_rho * nt..(i_rho + 1) * nt]
    }

    /// `[P, c, s]` at node `i_t` of density row `i_rho`.
    #[inline]
    fn values_at(&self, i_rho: usize, i_t: usize) -> [f64; 3] {
        self.values[i_rho * self.t.len() + i_t]
    }

    /// Where density ρ (kg/m³) lies on the density axis, with its weight in ln ρ: [`locate`],
    /// from the index's bin. ln is monotonic, so the node at or below ρ is the node at or
    /// below ln ρ.
    #[inline]
    fn locate_density(&self, rho_kg_m3: f64) -> (usize, f64, Option<bool>) {
        let n = self.rho.len();
        locate(
            n,
            (self.rho[0], self.rho[n - 1]),
            rho_kg_m3,
            || self.density_index.lower(&self.rho, rho_kg_m3),
            |i| self.ln_ratio(rho_kg_m3, i) * self.inverse_ln_rho_spacing[i],
        )
    }

    /// ln(ρ / ρ_i) for ρ at or above node i, 0 at the node itself: by [`ln_ratio_series`]
    /// where ρ is that close to the node (all of every ANEOS forsterite step above 400 kg/m³,
    /// and of ANEOS iron's above 1200 kg/m³).
    #[inline]
    fn ln_ratio(&self, rho_kg_m3: f64, i: usize) -> f64 {
        let node = self.rho[i];
        let z = (rho_kg_m3 - node) / (rho_kg_m3 + node);
        if z <= SERIES_LN_MAX_Z {
            ln_ratio_series(z)
        } else {
            rho_kg_m3.ln() - self.ln_rho[i]
        }
    }

    /// Where energy u lies along density row `i`: [`locate`], from the index's bucket.
    #[inline]
    fn locate_energy(&self, i: usize, u: f64) -> (usize, f64, Option<bool>) {
        let (row, buckets) = (self.row_energies(i), self.index.rows[i]);
        locate(
            row.len(),
            (buckets.lo, buckets.hi),
            u,
            || self.index.last_at_or_below(buckets, row, u),
            |j| (u - row[j]) / (row[j + 1] - row[j]),
        )
    }

    /// The `K` values `node(i_rho, i_t)` gives each node of density row `i`, interpolated at u,
    /// and which side of the row u fell off, if it did.
    #[inline(always)]
    fn interpolate_along_row<const K: usize>(
        &self,
        i: usize,
        u_j_kg: f64,
        node: &impl Fn(usize, usize) -> [f64; K],
    ) -> ([f64; K], Option<bool>) {
        let (j, w, off) = self.locate_energy(i, u_j_kg);
        let (a, b) = (node(i, j), node(i, j + 1));
        (std::array::from_fn(|q| lerp(a[q], b[q], w)), off)
    }

    /// The `K` values `node(i_rho, i_t)` gives each node, interpolated at (ρ, u): along u on
    /// the two density rows that bracket ρ, then in ln ρ between them.
    #[inline]
    fn interpolate<const K: usize>(
        &self,
        rho_kg_m3: f64,
        u_j_kg: f64,
        node: impl Fn(usize, usize) -> [f64; K],
    ) -> ([f64; K], OffGrid) {
        let (i, x, density_above) = self.locate_density(rho_kg_m3);
        let (a, off_a) = self.interpolate_along_row(i, u_j_kg, &node);
        let (b, off_b) = self.interpolate_along_row(i + 1, u_j_kg, &node);
        // Off in energy when off both rows on the same side (then the value is an edge value).
        let energy_above = match (off_a, off_b) {
            (Some(sa), Some(sb)) if sa == sb => Some(sa),
            _ => None,
        };
        (
            std::array::from_fn(|q| lerp(a[q], b[q], x)),
            OffGrid {
                density_above,
                energy_above,
            },
        )
    }

    /// The state at density ρ (kg/m³) and specific energy u (J/kg).
    pub fn state(&self, rho_kg_m3: f64, u_j_kg: f64) -> TableState {
        let ([p, c, t, s], off_grid) = self.interpolate(rho_kg_m3, u_j_kg, |i, j| {
            let [p, c, s] = self.values_at(i, j);
            [p, c, self.t[j], s]
        });
        TableState {
            pressure_pa: p,
            sound_speed_m_s: c,
            temperature_k: t,
            entropy_j_kg_k: s,
            off_grid,
        }
    }

    /// P (Pa) and c (m/s) at density ρ (kg/m³) and specific energy u (J/kg), and where the
    /// state was off the grid: [`Self::state`] without T and s, the engine's lookup.
    #[inline]
    pub fn pressure_sound_speed(&self, rho_kg_m3: f64, u_j_kg: f64) -> (f64, f64, OffGrid) {
        let ([p, c], off_grid) = self.interpolate(rho_kg_m3, u_j_kg, |i, j| {
            let [p, c, _] = self.values_at(i, j);
            [p, c]
        });
        (p, c, off_grid)
    }

    /// P, T and s at (ρ, u) with their partial derivatives along ρ (at constant u) and u (at
    /// constant ρ), of the interpolation itself: exact inside a cell, one-sided on a node (the
    /// cell [`Self::state`] interpolates in), and zero along an axis the state is off the grid
    /// in, where the edge value is held.
    pub fn gradients(&self, rho_kg_m3: f64, u_j_kg: f64) -> TableGradients {
        let (i, x, density_off) = self.locate_density(rho_kg_m3);
        // Per bracketing row: (P, T, s) at u and their slopes in u.
        let row = |k: usize| {
            let (j, w, off) = self.locate_energy(k, u_j_kg);
            let (a, b) = (self.values_at(k, j), self.values_at(k, j + 1));
            let (ta, tb) = (self.t[j], self.t[j + 1]);
            let e = self.row_energies(k);
            let du = e[j + 1] - e[j];
            let slope = |va: f64, vb: f64| {
                if off.is_some() || du <= 0.0 {
                    0.0
                } else {
                    (vb - va) / du
                }
            };
            [
                (lerp(a[0], b[0], w), slope(a[0], b[0])),
                (lerp(ta, tb, w), slope(ta, tb)),
                (lerp(a[2], b[2], w), slope(a[2], b[2])),
            ]
        };
        let (ra, rb) = (row(i), row(i + 1));
        // Values are linear in ln ρ between the rows: ∂/∂ρ = (v_b − v_a) / (ρ Δln ρ).
        let per_rho = if density_off.is_some() {
            0.0
        } else {
            1.0 / (rho_kg_m3 * (self.ln_rho[i + 1] - self.ln_rho[i]))
        };
        let gradient = |q: usize| Gradient {
            value: lerp(ra[q].0, rb[q].0, x),
            d_rho: (rb[q].0 - ra[q].0) * per_rho,
            d_u: lerp(ra[q].1, rb[q].1, x),
        };
        TableGradients {
            pressure: gradient(0),
            temperature: gradient(1),
            entropy: gradient(2),
        }
    }

    /// The range of u (J/kg) the two density rows bracketing ρ span.
    pub fn energy_range(&self, rho_kg_m3: f64) -> (f64, f64) {
        let (i, _, _) = self.locate_density(rho_kg_m3);
        let (a, b) = (self.row_energies(i), self.row_energies(i + 1));
        (a[0].min(b[0]), a[a.len() - 1].max(b[b.len() - 1]))
    }

    /// The u (J/kg) at which `quantity(state(ρ, u))`, non-decreasing in u, equals `target`,
    /// by bisection over the bracketing rows' energy range; off the range, its edge.
    fn solve_energy(
        &self,
        rho_kg_m3: f64,
        target: f64,
        quantity: impl Fn(&TableState) -> f64,
    ) -> (f64, OffGrid) {
        let (mut lo, mut hi) = self.energy_range(rho_kg_m3);
        let at_lo = self.state(rho_kg_m3, lo);
        let density_above = at_lo.off_grid.density_above;
        let off = |above| OffGrid {
            density_above,
            energy_above: Some(above),
        };
        if target.is_nan() || target < quantity(&at_lo) {
            return (lo, off(false));
        }
        if target > quantity(&self.state(rho_kg_m3, hi)) {
            return (hi, off(true));
        }
        // 200 halvings reach adjacent floating-point values from any f64 range.
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if quantity(&self.state(rho_kg_m3, mid)) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (
            hi,
            OffGrid {
                density_above,
                energy_above: None,
            },
        )
    }

    /// The specific energy (J/kg) at density ρ (kg/m³) and temperature T (K).
    pub fn energy_at_temperature(&self, rho_kg_m3: f64, t_k: f64) -> (f64, OffGrid) {
        self.solve_energy(rho_kg_m3, t_k, |s| s.temperature_k)
    }

    /// The specific energy (J/kg) at density ρ (kg/m³) and specific entropy s (J/K/kg).
    pub fn energy_at_entropy(&self, rho_kg_m3: f64, s_j_kg_k: f64) -> (f64, OffGrid) {
        self.solve_energy(rho_kg_m3, s_j_kg_k, |s| s.entropy_j_kg_k)
    }

    /// The reference density (kg/m³): the lowest density node on the isotherm nearest 300 K
    /// above which the pressure stays above 1 bar, i.e. where the cold, uncompressed
    /// material sits at ambient pressure.
    pub fn ambient_density_kg_m3(&self) -> f64 {
        let j = (0..self.t.len())
            .min_by(|&a, &b| {
                (self.t[a] - 300.0)
                    .abs()
                    .total_cmp(&(self.t[b] - 300.0).abs())
            })
            .unwrap_or(0);
        let nt = self.t.len();
        let above = (0..self.rho.len())
            .rev()
            .take_while(|&i| self.values[i * nt + j][0] > 1e5)
            .last()
            .unwrap_or(self.rho.len() - 1);
        self.rho[above]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ideal gas P = (γ − 1) ρ u with u = c_v T, s = c_v ln(T ρ^(1−γ)) + const, in the
    /// file format, on a log grid.
    fn ideal_gas_text(n_rho: usize, n_t: usize) -> String {
        let (gamma, cv) = (5.0 / 3.0, 1000.0);
        let rho: Vec<f64> = (0..n_rho)
            .map(|i| 10f64.powf(-2.0 + 5.0 * i as f64 / (n_rho - 1) as f64))
            .collect();
        let t: Vec<f64> = (0..n_t)
            .map(|j| 10f64.powf(1.0 + 4.0 * j as f64 / (n_t - 1) as f64))
            .collect();
        let mut out = String::from("# Material ideal gas\n# test\n20260101\n");
        out += &format!("{n_rho} {n_t}\n");
        out += &rho
            .iter()
            .map(|r| format!("{r:.17e}"))
            .collect::<Vec<_>>()
            .join(" ");
        out += "\n";
        out += &t
            .iter()
            .map(|x| format!("{x:.17e}"))
            .collect::<Vec<_>>()
            .join(" ");
        out += "\n";
        for &tt in &t {
            for &r in &rho {
                let u = cv * tt;
                let p = (gamma - 1.0) * r * u;
                let c = (gamma * p / r).sqrt();
                let s = cv * (tt * r.powf(1.0 - gamma)).ln() + 20_000.0;
                out += &format!("{u:.17e} {p:.17e} {c:.17e} {s:.17e}\n");
            }
        }
        out
    }

    #[test]
    fn nodes_are_reproduced_to_round_off() {
        let table = SesameTable::parse(&ideal_gas_text(12, 9)).unwrap();
        assert_eq!(table.material, "ideal gas");
        assert_eq!(table.dims(), (12, 9));
        for i in 0..12 {
            for j in 0..9 {
                let n = table.node(i, j);
                let s = table.state(n.density_kg_m3, n.energy_j_kg);
                assert!(!s.off_grid.any() || i == 0 || i == 11 || j == 0 || j == 8);
                assert!(
                    (s.pressure_pa / n.pressure_pa - 1.0).abs() < 1e-13,
                    "{i} {j}"
                );
                assert!((s.sound_speed_m_s / n.sound_speed_m_s - 1.0).abs() < 1e-13);
                assert!((s.temperature_k / n.temperature_k - 1.0).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn between_nodes_matches_the_gas_to_interpolation_order() {
        // At fixed u, P ∝ ρ is interpolated linearly in ln ρ: the midpoint error is
        // near cosh(Δ/2) − 1 ≈ Δ²/8 of P for a log step Δ (here Δ = ln 10 · 5/63 ≈ 0.183:
        // 4.2e-3; the maximum lies slightly off the midpoint, 0.1 % higher). Along u the
        // interpolation is exact.
        let table = SesameTable::parse(&ideal_gas_text(64, 33)).unwrap();
        let delta = (10f64).ln() * 5.0 / 63.0;
        let bound = (0.5 * delta).cosh() - 1.0;
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let rho = 10f64.powf(-1.9 + 4.8 * (k as f64 * 0.618).fract());
            let u = 1000.0 * 10f64.powf(1.1 + 3.8 * (k as f64 * 0.371).fract());
            let s = table.state(rho, u);
            assert!(!s.off_grid.any());
            let exact = (2.0 / 3.0) * rho * u;
            worst = worst.max((s.pressure_pa / exact - 1.0).abs());
            assert!((s.temperature_k / (u / 1000.0) - 1.0).abs() < 1e-12);
        }
        assert!(worst <= bound * 1.01, "worst {worst:e} > {bound:e}");
        assert!(worst > bound * 0.5, "worst {worst:e} far below {bound:e}");
    }

    #[test]
    fn the_series_logarithm_is_ln_to_round_off_where_it_is_taken() {
        let mut worst: f64 = 0.0;
        for k in 1..=10_000 {
            let ratio = 1.0 + (k as f64 / 10_000.0) * 0.0618;
            let z = (ratio - 1.0) / (ratio + 1.0);
            assert!(z <= SERIES_LN_MAX_Z);
            worst = worst.max((ln_ratio_series(z) / ratio.ln() - 1.0).abs());
        }
        // ln itself is good to half an ulp; the two differ by a few.
        assert!(worst < 4.0 * f64::EPSILON, "worst {worst:e}");
        assert_eq!(ln_ratio_series(0.0), 0.0);
    }

    #[test]
    fn fine_and_coarse_density_steps_interpolate_alike_in_ln_rho() {
        // 800 rows over five decades (ρ_{i+1}/ρ_i = 1.0145, the series' range) and 60 (1.21,
        // ln's): P ∝ ρ at fixed u, so the interpolated P/ρ_i follows (ρ_{i+1}/ρ_i)^x with x
        // the weight in ln ρ. Both must give the weight from ln ρ to round-off.
        for n_rho in [800, 60] {
            let table = SesameTable::parse(&ideal_gas_text(n_rho, 6)).unwrap();
            for k in 0..500 {
                let rho = 10f64.powf(-1.9 + 4.8 * (k as f64 * 0.618).fract());
                let u = 1000.0 * 10f64.powf(1.1 + 3.8 * (k as f64 * 0.371).fract());
                let i = table.rho.partition_point(|&r| r <= rho) - 1;
                let x = (rho.ln() - table.ln_rho[i]) / (table.ln_rho[i + 1] - table.ln_rho[i]);
                let (located, weight, off) = table.locate_density(rho);
                assert_eq!((located, off), (i, None));
                assert!(
                    (weight - x).abs() < 1e-12,
                    "{n_rho} rows, ρ = {rho}: {weight} {x}"
                );
                let p = table.state(rho, u).pressure_pa;
                let (a, b) = (table.rho[i], table.rho[i + 1]);
                let expected = (2.0 / 3.0) * u * ((1.0 - x) * a + x * b);
                assert!(
                    (p / expected - 1.0).abs() < 1e-12,
                    "{n_rho} rows, ρ = {rho}"
                );
            }
        }
    }

    #[test]
    fn temperature_and_entropy_round_trip() {
        let table = SesameTable::parse(&ideal_gas_text(40, 30)).unwrap();
        for k in 0..50 {
            let rho = 10f64.powf(-1.5 + 4.0 * (k as f64 * 0.618).fract());
            let t = 10f64.powf(1.5 + 3.0 * (k as f64 * 0.371).fract());
            let (u, off) = table.energy_at_temperature(rho, t);
            assert!(!off.any());
            assert!((table.state(rho, u).temperature_k / t - 1.0).abs() < 1e-12);
            let s = table.state(rho, u).entropy_j_kg_k;
            let (u2, off) = table.energy_at_entropy(rho, s);
            assert!(!off.any());
            assert!((u2 / u - 1.0).abs() < 1e-10, "{u2} {u}");
        }
    }

    #[test]
    fn off_grid_states_are_flagged_not_hidden() {
        let table = SesameTable::parse(&ideal_gas_text(10, 8)).unwrap();
        let s = table.state(1e4, 1e5);
        assert_eq!(s.off_grid.density_above, Some(true));
        let s = table.state(1.0, 1.0);
        assert_eq!(s.off_grid.energy_above, Some(false));
        assert_eq!(
            s.pressure_pa,
            table.state(1.0, 1e4).pressure_pa.min(s.pressure_pa)
        );
        let (_, off) = table.energy_at_temperature(1.0, 1e9);
        assert_eq!(off.energy_above, Some(true));
        assert!(table.state(f64::NAN, 1e5).off_grid.any());
    }

    /// A table on uneven axes (density gaps from 1e-4 to 0.5 in ln ρ) whose rows crowd their
    /// energies (runs of nodes a few ulps apart, then wide gaps), as ANEOS's cold rows do.
    fn uneven_table() -> SesameTable {
        let mut next = {
            let mut state = 0x9e37_79b9_7f4a_7c15_u64;
            move || {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64
            }
        };
        let (n_rho, n_t) = (40, 300);
        let mut ln = 0.0;
        let rho: Vec<f64> = (0..n_rho)
            .map(|_| {
                ln += 1e-4 * 5000f64.powf(next());
                ln.exp()
            })
            .collect();
        let t: Vec<f64> = (0..n_t).map(|j| 10.0 + j as f64).collect();
        let mut u = Vec::with_capacity(n_rho * n_t);
        for _ in 0..n_rho {
            let mut e = -1e5 * next();
            for j in 0..n_t {
                u.push(e);
                e += if (j / 40) % 2 == 0 {
                    1e-9 * next()
                } else {
                    1e4 * next()
                };
            }
        }
        let p = (0..u.len()).map(|k| k as f64).collect::<Vec<_>>();
        let (c, s) = (p.clone(), p.clone());
        SesameTable::from_grid("uneven".into(), 20260101, rho, t, [u, p, c, s]).unwrap()
    }

    #[test]
    fn the_indexed_search_finds_the_cell_bisection_finds() {
        let table = uneven_table();
        let (n_rho, n_t) = table.dims();
        // Bisection over the whole axis: the last node at or below x, or the edge cell.
        let bisect =
            |axis: &[f64], x: f64| axis.partition_point(|&a| a <= x).clamp(1, axis.len() - 1) - 1;
        let mut probes = 0;
        for i in 0..n_rho - 1 {
            for k in 0..4 * n_t {
                // Nodes themselves, and points between them, on both bracketing rows' scale.
                let row = table.row_energies(i);
                let j = k % (n_t - 1);
                let x = match k / (n_t - 1) {
                    0 => row[j],
                    1 => 0.5 * (row[j] + row[j + 1]),
                    2 => row[j + 1] - (row[j + 1] - row[j]) * 1e-3,
                    _ => table.row_energies(i + 1)[j],
                };
                for r in [i, i + 1] {
                    let e = table.row_energies(r);
                    if x > e[0] && x < e[n_t - 1] {
                        assert_eq!(
                            table.locate_energy(r, x).0,
                            bisect(e, x),
                            "row {r}, u = {x:e}"
                        );
                        probes += 1;
                    }
                }
            }
            let (r0, r1) = (table.rho[i], table.rho[i + 1]);
            for x in [r0, (r0 * r1).sqrt(), r1 * (1.0 - f64::EPSILON)] {
                if x > table.rho[0] {
                    let found = table.locate_density(x).0;
                    assert_eq!(found, bisect(&table.rho, x), "ρ = {x:e}");
                    assert_eq!(found, bisect(&table.ln_rho, x.ln()), "ρ = {x:e}");
                }
            }
        }
        assert!(probes > 30_000, "{probes} probes");
    }

    #[test]
    fn zero_first_nodes_are_dropped_and_dips_lowered() {
        let rho = vec![0.0, 1.0, 2.0, 4.0];
        let t = vec![0.0, 10.0, 20.0];
        let n = rho.len() * t.len();
        let mut u: Vec<f64> = (0..n).map(|k| (k % 3) as f64 * 10.0).collect();
        u[3 * 2 + 1] = 25.0; // density node 2, T node 1 above T node 2: lowered to 20
        let p = vec![1.0; n];
        let table =
            SesameTable::from_grid("x".into(), 1, rho, t, [u, p.clone(), p.clone(), p]).unwrap();
        assert_eq!(table.dims(), (3, 2));
        assert!(table.repairs.zero_density_node_dropped);
        assert!(table.repairs.zero_temperature_node_dropped);
        assert_eq!(table.repairs.energy_nodes_lowered, 1);
        assert_eq!(table.node(1, 0).energy_j_kg, 20.0);
    }

    #[test]
    fn damaged_files_are_refused_with_the_reason() {
        let good = ideal_gas_text(5, 4);
        let cut = &good[..good.len() / 2];
        let err = SesameTable::parse(cut).unwrap_err();
        assert!(err.contains("ends before"), "{err}");
        let huge = "# Material x\n20200101\n99999 99999\n1 2 3\n";
        let err = SesameTable::parse(huge).unwrap_err();
        assert!(err.contains("more than the file"), "{err}");
        let bad = good.replacen("20260101", "2026-01-01", 1);
        assert!(SesameTable::parse(&bad)
            .unwrap_err()
            .contains("version date"));
        let nan = good.replacen("1.00000000000000000e1 ", "nan ", 1);
        assert!(SesameTable::parse(&nan).is_err());
        let decreasing = "# Material x\n1\n2 2\n2 1\n1 2\n1 1 1 1\n1 1 1 1\n1 1 1 1\n1 1 1 1\n";
        let err = SesameTable::parse(decreasing).unwrap_err();
        assert!(err.contains("density nodes must increase"), "{err}");
        let one = |v: f64| vec![v];
        let err = SesameTable::from_grid(
            "x".into(),
            1,
            one(1.0),
            vec![1.0, 2.0],
            [one(1.0), one(1.0), one(1.0), one(1.0)],
        )
        .unwrap_err();
        assert!(err.contains("at least two nodes"), "{err}");
    }
}
