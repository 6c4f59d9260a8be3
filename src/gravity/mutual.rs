//! Mutual gravity (`gravity = "fmm"`): the fast multipole method of Dehnen (2000, 2002) on
//! the same tree and moments as the Barnes–Hut walk, so that the forces conserve momentum.
//!
//! The one-sided walk gives each group its own view of the rest of the tree, so the force it
//! puts on A from B is not minus the one on B from A, and an isolated body's accelerations sum
//! to a net force (up to 5e-5 of the mean |a| on simulation 2's remnant at θ = 0.7,
//! `examples/gravity_net_force.rs`). Here one walk of node pairs decides every interaction
//! once for both sides:
//! - a pair of nodes A, B whose extents about their centres of mass b_A + b_B are under θ
//!   times their distance r, with every particle pair beyond the softening, interacts as
//!   multipoles (M2L): each node's field enters the other's local expansion about its
//!   centre of mass;
//! - a pair of walk groups (`Tree::groups`, up to 64 particles) otherwise close is summed
//!   particle by particle, each pair's softened force antisymmetric;
//! - otherwise the larger node is opened.
//!
//! The local expansions are then passed down the tree (L2L, exact for the polynomial they
//! are) and evaluated at each particle (L2P). Both sides of a multipole pair take the same
//! terms of the expansion of the pair force about R = z_A − z_B: monopole–monopole and both
//! second moments (the quadrupole's field at the other's centre, the monopole's second
//! derivative against the particles' spread), and no third-order term. Summed over a node's
//! particles about its centre of mass, the first-order terms vanish, so the force on A is
//! minus the force on B to round-off (Dehnen 2000, §2.2), and so is the total momentum
//! change of an evaluation of every particle (`tests/gravity.rs`).
//!
//! With `active`, only the nodes above active particles take local expansions, and only
//! the groups holding one are evaluated; the walk of pairs is the same, so a particle's force does not
//! depend on which others are active.

use super::{GravityTree, Local, Multipoles, NearParticles, G};
use rayon::prelude::*;

/// The interactions one walk of node pairs decides.
#[derive(Default)]
struct Pairs {
    /// Node pairs that interact as multipoles (each pair once).
    far: Vec<(u32, u32)>,
    /// Terminal pairs summed particle by particle (each pair once; each with itself too).
    near: Vec<(u32, u32)>,
}

/// Each node's partners, both ways round, in compressed rows.
struct Partners {
    offsets: Vec<usize>,
    nodes: Vec<u32>,
}

impl Partners {
    /// The rows of `n` nodes from `pairs`, each pair entered for both its nodes (once for a
    /// node paired with itself).
    fn of(n: usize, pairs: &[(u32, u32)]) -> Self {
        let mut count = vec![0usize; n + 1];
        for &(a, b) in pairs {
            count[a as usize + 1] += 1;
            if a != b {
                count[b as usize + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut nodes = vec![0u32; count[n]];
        let mut put = |at: u32, partner: u32| {
            nodes[fill[at as usize]] = partner;
            fill[at as usize] += 1;
        };
        for &(a, b) in pairs {
            put(a, b);
            if a != b {
                put(b, a);
            }
        }
        Partners {
            offsets: count,
            nodes,
        }
    }

    fn row(&self, n: usize) -> &[u32] {
        &self.nodes[self.offsets[n]..self.offsets[n + 1]]
    }
}

impl Local {
    /// The same expansion about a centre moved by `s` (m): exact, the acceleration being a
    /// quadratic polynomial of the offset.
    fn shifted(&self, s: [f64; 3]) -> Local {
        let (a, phi) = self.field_at(s);
        let k = &self.k;
        // J + K·s, component by component (xx, yy, zz, xy, xz, yz).
        let ks = |i: [usize; 3]| k[i[0]] * s[0] + k[i[1]] * s[1] + k[i[2]] * s[2];
        let j = [
            self.j[0] + ks([0, 3, 4]),
            self.j[1] + ks([5, 1, 6]),
            self.j[2] + ks([7, 8, 2]),
            self.j[3] + ks([3, 5, 9]),
            self.j[4] + ks([4, 9, 7]),
            self.j[5] + ks([9, 6, 8]),
        ];
        Local {
            phi,
            a,
            j,
            k: self.k,
        }
    }

    fn add(&mut self, o: &Local) {
        self.phi += o.phi;
        for i in 0..3 {
            self.a[i] += o.a[i];
        }
        for i in 0..6 {
            self.j[i] += o.j[i];
        }
        for i in 0..10 {
            self.k[i] += o.k[i];
        }
    }
}

impl GravityTree<'_> {
    /// Accelerations (m/s²) and potentials (J/kg) of every particle (original order) by the
    /// mutual method at opening angle `theta` (module doc); with `active` (original order),
    /// only those particles' (the others get zeros).
    pub fn mutual_accelerations(
        &self,
        theta: f64,
        active: Option<&[bool]>,
    ) -> (Vec<[f64; 3]>, Vec<f64>) {
        let t = self.tree;
        let n_nodes = t.nodes.len();
        // The walk groups (`Tree::groups`) are the terminal nodes: pairs of them that the
        // criterion does not accept are summed particle by particle, and each is evaluated
        // with one list of near particles, so that list serves up to 64 particles.
        let mut terminal = vec![false; n_nodes];
        for &g in t.groups() {
            terminal[g] = true;
        }
        let pairs = self.node_pairs(theta, &terminal);
        let far = Partners::of(n_nodes, &pairs.far);
        let near = Partners::of(n_nodes, &pairs.near);
        // Whether a node has an active particle: prefix sums over the tree order.
        let mut before = vec![0usize; t.positions.len() + 1];
        for s in 0..t.positions.len() {
            before[s + 1] = before[s] + usize::from(active.is_none_or(|a| a[t.order[s]]));
        }
        let wanted = |n: usize| before[t.nodes[n].end] > before[t.nodes[n].start];
        let mut locals: Vec<Local> = (0..n_nodes)
            .into_par_iter()
            .map_init(Multipoles::default, |list, a| {
                // Nodes below the groups, and those without an active particle, take none.
                if !wanted(a) || far.row(a).is_empty() {
                    return Local::default();
                }
                list.clear();
                for &b in far.row(a) {
                    list.push(&self.moments[b as usize]);
                }
                list.local_at(self.moments[a].com)
            })
            .collect();
        // Children follow their parent in `nodes`, so one forward pass carries each
        // expansion down.
        for a in 0..n_nodes {
            if !wanted(a) || terminal[a] {
                continue;
            }
            let parent = locals[a];
            for c in t.nodes[a].child_indices() {
                let shift = super::sub(self.moments[c].com, self.moments[a].com);
                locals[c].add(&parent.shifted(shift));
            }
        }
        let fields: Vec<(usize, [f64; 3], f64)> = t
            .groups()
            .par_iter()
            .filter(|&&l| wanted(l))
            .map_init(NearParticles::default, |list, &l| {
                list.clear();
                for &b in near.row(l) {
                    for j in t.range(b as usize) {
                        list.push(j, t.positions[j], self.masses[j], self.softening[j]);
                    }
                }
                let centre = self.moments[l].com;
                t.range(l)
                    .filter(|&s| active.is_none_or(|a| a[t.order[s]]))
                    .map(|s| {
                        let x = t.positions[s];
                        let (mut a, mut phi) = locals[l].field_at(super::sub(x, centre));
                        let (near_a, near_phi) = list.field_at(s, x, self.softening[s]);
                        for k in 0..3 {
                            a[k] = G * (a[k] + near_a[k]);
                        }
                        phi = G * (phi + near_phi);
                        (s, a, phi)
                    })
                    .collect::<Vec<_>>()
            })
            .flatten()
            .collect();
        let mut acc = vec![[0.0; 3]; t.positions.len()];
        let mut pot = vec![0.0; t.positions.len()];
        for (s, a, p) in fields {
            acc[t.order[s]] = a;
            pot[t.order[s]] = p;
        }
        (acc, pot)
    }

    /// One walk of node pairs from the root with itself (module doc), down to the nodes
    /// `terminal` marks at most.
    fn node_pairs(&self, theta: f64, terminal: &[bool]) -> Pairs {
        let t = self.tree;
        let mut pairs = Pairs::default();
        let mut stack = vec![(0usize, 0usize)];
        while let Some((a, b)) = stack.pop() {
            let (na, nb) = (&t.nodes[a], &t.nodes[b]);
            if a == b {
                if terminal[a] {
                    pairs.near.push((a as u32, a as u32));
                } else {
                    let children: Vec<usize> = na.child_indices().collect();
                    for (i, &ci) in children.iter().enumerate() {
                        for &cj in &children[i..] {
                            stack.push((ci, cj));
                        }
                    }
                }
                continue;
            }
            let (ma, mb) = (&self.moments[a], &self.moments[b]);
            let r = super::norm(super::sub(ma.com, mb.com));
            let extent = ma.bmax + mb.bmax;
            if extent < theta * r && r > extent + ma.eps_max.max(mb.eps_max) {
                pairs.far.push((a as u32, b as u32));
            } else if terminal[a] && terminal[b] {
                pairs.near.push((a as u32, b as u32));
            } else if terminal[b] || (!terminal[a] && ma.bmax >= mb.bmax) {
                stack.extend(na.child_indices().map(|c| (c, b)));
            } else {
                stack.extend(nb.child_indices().map(|c| (a, c)));
            }
        }
        pairs
    }
}
