//! T1 transitions (neighbour exchanges) for shells with fixed-topology minima on collapsed edges:
//! a lateral face whose edge has shrunk below a threshold is flipped to the other pair of cells.
//! Random shells need this: without it their short edges would have to pass through zero length,
//! where the energy is not smooth (the paper anneals its random shells with T1s for the same reason).

use super::energy::{V3, add, dot, norm, scale, sub};
use super::mesh::Shell;
use super::minimise::minimise_observed;
use super::{Result, ShellError};
use crate::constrained::topology::{Change, WhenNothingToChange, minimise_with_changes};
use crate::constrained::{Report, SolverOptions, StallTest};

/// The ccw triangle (cells) of each corner, recovered from the cell polygons.
fn corner_triangles(shell: &Shell) -> Vec<[usize; 3]> {
    let mut tri: Vec<Vec<usize>> = vec![Vec::with_capacity(3); shell.n_corners];
    for (c, poly) in shell.cells.iter().enumerate() {
        for &j in poly {
            tri[j].push(c);
        }
    }
    let centre = |c: usize| -> V3 {
        let p = &shell.cells[c];
        let mut m = [0.0; 3];
        for &j in p {
            m = add(
                m,
                add(shell.pos(shell.apical(j)), shell.pos(shell.basal(j))),
            );
        }
        scale(m, 0.5 / p.len() as f64)
    };
    tri.iter()
        .map(|t| {
            let (a, b, c) = (t[0], t[1], t[2]);
            let (pa, pb, pc) = (centre(a), centre(b), centre(c));
            let n = super::energy::cross(sub(pb, pa), sub(pc, pa));
            if dot(n, add(add(pa, pb), pc)) >= 0.0 {
                [a, b, c]
            } else {
                [a, c, b]
            }
        })
        .collect()
}

/// Flip every lateral face whose apical or basal edge is shorter than `min_len`, skipping
/// faces that touch an already flipped one this round, cells that would drop below 4 sides and
/// pairs that are already neighbours. Returns the number of flips.
pub fn flip_short_edges(shell: &mut Shell, min_len: f64) -> Result<usize> {
    let order: Vec<(f64, usize)> = shell
        .laterals
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let (j, k) = (l.corners[0], l.corners[1]);
            let la = norm(sub(shell.pos(shell.apical(j)), shell.pos(shell.apical(k))));
            let lb = norm(sub(shell.pos(shell.basal(j)), shell.pos(shell.basal(k))));
            (la.min(lb), i)
        })
        .filter(|(l, _)| *l < min_len)
        .collect();
    Ok(flip_laterals(shell, order, min_len, &mut |_, _| true)?.len())
}

/// One neighbour exchange: the pair of cells that lost its lateral face and the pair that gained one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Flip {
    pub removed: (usize, usize),
    pub created: (usize, usize),
}

/// The T1 flip itself: flip the lateral faces `candidates` (key, lateral index; smallest key
/// first), skipping faces that touch an already flipped one, cells that would drop below 4 sides,
/// pairs that are already neighbours and flips `allow(removed, created)` refuses (pairs as
/// (min, max)). The new edge's corners sit `new_len` apart across the old edge's midpoint, on
/// the apical and the basal side alike. Returns the flips made.
pub fn flip_laterals(
    shell: &mut Shell,
    candidates: Vec<(f64, usize)>,
    new_len: f64,
    allow: &mut dyn FnMut((usize, usize), (usize, usize)) -> bool,
) -> Result<Vec<Flip>> {
    let min_len = new_len;
    let mut done = Vec::new();
    let mut tris = corner_triangles(shell);
    let mut touched = vec![false; shell.n_cells()];
    let mut nsides: Vec<usize> = shell.cells.iter().map(|p| p.len()).collect();
    let mut neighbours: std::collections::HashSet<(usize, usize)> = shell
        .laterals
        .iter()
        .map(|l| (l.cells[0].min(l.cells[1]), l.cells[0].max(l.cells[1])))
        .collect();
    let mut x = shell.x.clone();
    let mut flips = 0;
    let mut order = candidates;
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (_, li) in order {
        let l = shell.laterals[li];
        let (c, d) = (l.cells[0], l.cells[1]);
        let (j, k) = (l.corners[0], l.corners[1]);
        let e = *tris[j]
            .iter()
            .find(|&&q| q != c && q != d)
            .expect("third cell");
        let f = *tris[k]
            .iter()
            .find(|&&q| q != c && q != d)
            .expect("third cell");
        let key = (e.min(f), e.max(f));
        if [c, d, e, f].iter().any(|&q| touched[q])
            || nsides[c] <= 4
            || nsides[d] <= 4
            || neighbours.contains(&key)
            || e == f
            || !allow((c.min(d), c.max(d)), key)
        {
            continue;
        }
        // Corner j is the triangle (d, c, e) and k is (c, d, f) (cell c sees the edge j → k), so the
        // quad is c → e → d → f (ccw); the new diagonal e–f gives j = (c, e, f) and k = (e, d, f).
        tris[j] = [c, e, f];
        tris[k] = [e, d, f];
        // Corners j and k move to either side of the old edge's midpoint, toward c and d.
        for (vj, vk) in [
            (shell.apical(j), shell.apical(k)),
            (shell.basal(j), shell.basal(k)),
        ] {
            let pj = shell.pos(vj);
            let pk = shell.pos(vk);
            let mid = scale(add(pj, pk), 0.5);
            let cen = |q: usize| {
                let p = &shell.cells[q];
                let mut m = [0.0; 3];
                for &jj in p {
                    m = add(
                        m,
                        shell.pos(if vj < shell.n_corners {
                            shell.apical(jj)
                        } else {
                            shell.basal(jj)
                        }),
                    );
                }
                scale(m, 1.0 / p.len() as f64)
            };
            let dir = sub(cen(c), cen(d));
            let u = scale(dir, 1.0 / norm(dir).max(1e-300));
            let half = 0.5 * min_len;
            for a in 0..3 {
                x[3 * vj + a] = mid[a] + half * u[a];
                x[3 * vk + a] = mid[a] - half * u[a];
            }
        }
        for q in [c, d, e, f] {
            touched[q] = true;
        }
        nsides[c] -= 1;
        nsides[d] -= 1;
        nsides[e] += 1;
        nsides[f] += 1;
        neighbours.remove(&(c.min(d), c.max(d)));
        neighbours.insert(key);
        done.push(Flip {
            removed: (c.min(d), c.max(d)),
            created: key,
        });
        flips += 1;
    }
    if flips > 0 {
        let cells = super::build::cells_from_triangles(&tris, shell.n_cells())?;
        let mut new = Shell::from_cells(cells, x, 1.0, 1.0)?;
        new.gamma_a = shell.gamma_a.clone();
        new.gamma_b = shell.gamma_b.clone();
        new.gamma_l = shell.gamma_l;
        new.target_volume = shell.target_volume;
        *shell = new;
    }
    Ok(done)
}

/// Shortest apical or basal edge of a lateral face.
pub fn shortest_edge(shell: &Shell) -> f64 {
    shell
        .laterals
        .iter()
        .map(|l| {
            let (j, k) = (l.corners[0], l.corners[1]);
            norm(sub(shell.pos(shell.apical(j)), shell.pos(shell.apical(k)))).min(norm(sub(
                shell.pos(shell.basal(j)),
                shell.pos(shell.basal(k)),
            )))
        })
        .fold(f64::INFINITY, f64::min)
}

/// T1 flips of lateral faces whose edges are shorter than `min_len`, as a topology change.
pub struct ShortEdgeFlips {
    pub min_len: f64,
    /// Flips made so far.
    pub flips: usize,
}

impl Change<Shell, ShellError> for ShortEdgeFlips {
    fn apply(&mut self, shell: &mut Shell, _p: Option<&[f64]>) -> Result<usize> {
        let n = flip_short_edges(shell, self.min_len)?;
        self.flips += n;
        Ok(n)
    }
}

/// Minimise with T1 transitions: bounded minimisations (at most 2000 iterations, stalled after
/// 300 without the gradient halving) alternated with flips of edges shorter than `min_len`, at
/// most `rounds` of each, then, unless a bounded one converged, one minimisation with `opts`
/// itself (also as soon as a round finds nothing to flip). Returns the last report and the total number of flips.
pub fn minimise_with_t1(
    shell: &mut Shell,
    opts: &SolverOptions,
    min_len: f64,
    rounds: usize,
) -> Result<(Report, usize)> {
    let stall = match opts.stall {
        StallTest::GradientNotHalved { iterations } => StallTest::GradientNotHalved {
            iterations: iterations.min(300),
        },
        s => s,
    };
    let bounded = SolverOptions {
        stall,
        max_iter: opts.max_iter.min(2000),
        ..opts.clone()
    };
    let mut flips = ShortEdgeFlips { min_len, flips: 0 };
    let out = minimise_with_changes(
        shell,
        &mut flips,
        rounds,
        WhenNothingToChange::FinalRun,
        &mut |shell, checked, watch| {
            let o = if checked { &bounded } else { opts };
            let topo = shell.clone();
            Ok(minimise_observed(shell, o, &mut |pr| watch(&topo, pr))?)
        },
    )?;
    Ok((out.report, flips.flips))
}
