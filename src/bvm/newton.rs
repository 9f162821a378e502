//! The KKT system of one Newton step on the manifold of fixed body volumes:
//!
//! ```text
//! [ H + μ I   Jᵀ ] [ d ]   [ −p ]
//! [ J         0  ] [ ν ] = [  0 ]
//! ```
//!
//! H the Hessian of the Lagrangian E − λ·V ([`super::hessian`]), J the volume Jacobian, p the
//! projected gradient, μ ≥ 0 a Levenberg–Marquardt shift. The solution d is tangent (J d = 0) and
//! minimises the quadratic model on the tangent space whenever H + μI is positive there, so H itself
//! may be indefinite in the few directions normal to the constraints (the pressure term makes it so).
//!
//! Solved by faer's sparse LDLᵀ (supernodal, approximate-minimum-degree ordering): one symbolic
//! analysis per topology, a numeric factorisation per step (and per μ tried), one step of iterative
//! refinement. LDLᵀ without pivoting is used on this symmetric indefinite matrix: a constraint's
//! pivot is the (negative) Schur complement −J (H + μI)⁻¹ Jᵀ once its unknowns are eliminated, so a
//! constraint the ordering would eliminate before all of them is moved behind them
//! ([`constraints_after_their_unknowns`]); a zero pivot or a poor residual is reported and the
//! caller raises μ.

use super::energy::Evaluator;
use super::hessian::Hessian;
use crate::constrained::{Basis, SecondOrderError};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// Where a KKT entry comes from.
#[derive(Debug, Clone, Copy)]
enum Src {
    /// Average of Hessian block entries (k1, e1) and (k2, e2) (the (i, j) and (j, i) entries); a
    /// diagonal entry also gets μ.
    Hess(u32, u8, u32, u8, bool),
    /// Jacobian entry e, component a.
    Jac(u32, u8),
    /// Constraint diagonal.
    Zero,
}

pub struct Kkt {
    n: usize,
    nx: usize,
    /// Per vertex: the offset of its unknowns, and its basis (None: all free, 3 each).
    off: Vec<usize>,
    bases: Option<Vec<Basis>>,
    /// Reduced Hessian blocks B_vᵀ H_vw B_w and Jacobian entries J_e B_v (bases only).
    rblocks: Vec<[f64; 9]>,
    rjac: Vec<[f64; 3]>,
    block_rows: Vec<u32>,
    jac_vert: Vec<usize>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    src: Vec<Src>,
    vals: Vec<f64>,
    symbolic: SymbolicCholesky<usize>,
    lval: Vec<f64>,
    mem: MemBuffer,
    pub factorisations: usize,
}

impl Kkt {
    pub(crate) fn new(
        hess: &Hessian,
        ev: &Evaluator,
        nb: usize,
        bases: Option<&[Basis]>,
    ) -> Result<Self, SecondOrderError> {
        let nv = hess.nbr_off.len() - 1;
        let dim = |v: usize| bases.map_or(3, |b| b[v].dim as usize);
        let mut off = Vec::with_capacity(nv + 1);
        off.push(0);
        for v in 0..nv {
            off.push(off[v] + dim(v));
        }
        let nx = off[nv];
        let n = nx + nb;
        // Bodies (and Jacobian entries) of each vertex, by body.
        let mut vb: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nv];
        for b in 0..nb {
            for e in ev.jac_off[b]..ev.jac_off[b + 1] {
                vb[ev.jac_vert[e]].push((b, e));
            }
        }
        let mut col_ptr = vec![0usize];
        let mut row_idx = Vec::new();
        let mut src = Vec::new();
        for v in 0..nv {
            for a in 0..dim(v) {
                let j = off[v] + a;
                for k in hess.nbr_off[v]..hess.nbr_off[v + 1] {
                    let w = hess.nbr[k];
                    if w < v {
                        continue;
                    }
                    let k2 = hess.slot(w, v);
                    for b in 0..dim(w) {
                        let i = off[w] + b;
                        if i < j {
                            continue;
                        }
                        row_idx.push(i);
                        // (i, j) = block(w, v)[b][a]; (j, i) = block(v, w)[a][b].
                        src.push(Src::Hess(
                            k2 as u32,
                            (3 * b + a) as u8,
                            k as u32,
                            (3 * a + b) as u8,
                            i == j,
                        ));
                    }
                }
                for &(b, e) in &vb[v] {
                    row_idx.push(nx + b);
                    src.push(Src::Jac(e as u32, a as u8));
                }
                col_ptr.push(row_idx.len());
            }
        }
        for b in 0..nb {
            row_idx.push(nx + b);
            src.push(Src::Zero);
            col_ptr.push(row_idx.len());
        }
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = |ordering| {
            factorize_symbolic_cholesky(sym, Side::Lower, ordering, Default::default())
                .map_err(|e| SecondOrderError::Symbolic(format!("{e:?}")))
        };
        let mut symbolic_amd = symbolic(SymmetricOrdering::Amd)?;
        if let Some((fwd, inv)) = symbolic_amd
            .perm()
            .and_then(|p| constraints_after_their_unknowns(p.arrays().0, nx, &col_ptr, &row_idx))
        {
            let perm = faer::perm::PermRef::<usize>::new_checked(&fwd, &inv, n);
            symbolic_amd = symbolic(SymmetricOrdering::Custom(perm))?;
        }
        let symbolic = symbolic_amd;
        let lval = vec![0.0; symbolic.len_val()];
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let mem = MemBuffer::try_new(req).map_err(|_| SecondOrderError::OutOfMemory)?;
        let nnz = row_idx.len();
        let mut block_rows = vec![0u32; hess.nbr.len()];
        for v in 0..nv {
            for k in hess.nbr_off[v]..hess.nbr_off[v + 1] {
                block_rows[k] = v as u32;
            }
        }
        let reduced = bases.is_some();
        Ok(Self {
            n,
            nx,
            off,
            bases: bases.map(|b| b.to_vec()),
            rblocks: if reduced {
                vec![[0.0; 9]; hess.nbr.len()]
            } else {
                Vec::new()
            },
            rjac: if reduced {
                vec![[0.0; 3]; ev.jac_vert.len()]
            } else {
                Vec::new()
            },
            block_rows,
            jac_vert: ev.jac_vert.clone(),
            col_ptr,
            row_idx,
            src,
            vals: vec![0.0; nnz],
            symbolic,
            lval,
            mem,
            factorisations: 0,
        })
    }

    /// New bases with the same number of unknowns per vertex (false, unchanged, otherwise: the
    /// symbolic factorisation would not fit).
    pub(crate) fn set_bases(&mut self, bases: Option<&[Basis]>) -> bool {
        match (&mut self.bases, bases) {
            (None, None) => true,
            (Some(old), Some(new))
                if old.len() == new.len() && old.iter().zip(new).all(|(a, b)| a.dim == b.dim) =>
            {
                old.copy_from_slice(new);
                true
            }
            _ => false,
        }
    }

    fn fill(&mut self, hess: &Hessian, jac: &[[f64; 3]], mu: f64) {
        let (blocks, jac): (&[[f64; 9]], &[[f64; 3]]) = match &self.bases {
            None => (&hess.blocks, jac),
            Some(bases) => {
                // B_vᵀ H_vw B_w: entry (a, b) = Σ_cd B_v[a]_c H[3c + d] B_w[b]_d.
                for (k, rb) in self.rblocks.iter_mut().enumerate() {
                    let (bv, bw) = (&bases[self.block_rows[k] as usize], &bases[hess.nbr[k]]);
                    let h = &hess.blocks[k];
                    for a in 0..bv.dim as usize {
                        let mut hb = [0.0; 3];
                        for d in 0..3 {
                            hb[d] = (0..3).map(|c| bv.cols[a][c] * h[3 * c + d]).sum();
                        }
                        for b in 0..bw.dim as usize {
                            rb[3 * a + b] = (0..3).map(|d| hb[d] * bw.cols[b][d]).sum();
                        }
                    }
                }
                for (e, rj) in self.rjac.iter_mut().enumerate() {
                    let bv = &bases[self.jac_vert[e]];
                    for a in 0..bv.dim as usize {
                        rj[a] = (0..3).map(|c| jac[e][c] * bv.cols[a][c]).sum();
                    }
                }
                (&self.rblocks, &self.rjac)
            }
        };
        for (v, s) in self.vals.iter_mut().zip(&self.src) {
            *v = match *s {
                Src::Hess(k1, e1, k2, e2, diag) => {
                    0.5 * (blocks[k1 as usize][e1 as usize] + blocks[k2 as usize][e2 as usize])
                        + if diag { mu } else { 0.0 }
                }
                Src::Jac(e, a) => jac[e as usize][a as usize],
                Src::Zero => 0.0,
            };
        }
    }

    /// Solve for the tangent step d (length 3 nv) from −p with shift μ (in the bases' coordinates
    /// if there are bases: d = B d_r, right-hand side −Bᵀ p). Returns the relative
    /// residual of the KKT system after one step of iterative refinement, or Err on a zero pivot.
    pub(crate) fn solve(
        &mut self,
        hess: &Hessian,
        jac: &[[f64; 3]],
        mu: f64,
        p: &[f64],
        d: &mut [f64],
    ) -> Result<f64, SecondOrderError> {
        self.fill(hess, jac, mu);
        self.factorisations += 1;
        let n = self.n;
        let nx = self.nx;
        let (col_ptr, row_idx, vals) = (&self.col_ptr, &self.row_idx, &self.vals);
        let sym = SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx);
        let a = SparseColMatRef::new(sym, vals);
        let ldlt = self
            .symbolic
            .factorize_numeric_ldlt(
                &mut self.lval,
                a,
                Side::Lower,
                LdltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.mem),
                Default::default(),
            )
            .map_err(|e| SecondOrderError::Numeric(format!("{e:?}")))?;
        let mut rhs = vec![0.0; n];
        match &self.bases {
            None => rhs[..nx].iter_mut().zip(p).for_each(|(r, q)| *r = -q),
            Some(bases) => {
                for (v, b) in bases.iter().enumerate() {
                    for a in 0..b.dim as usize {
                        rhs[self.off[v] + a] =
                            -(0..3).map(|c| b.cols[a][c] * p[3 * v + c]).sum::<f64>();
                    }
                }
            }
        }
        let mut sol = rhs.clone();
        ldlt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut sol, n, 1),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
        let mut r = vec![0.0; n];
        let resid = |sol: &[f64], r: &mut [f64]| -> f64 {
            kkt_mul(col_ptr, row_idx, vals, sol, r);
            let mut num = 0.0;
            for i in 0..n {
                r[i] = rhs[i] - r[i];
                num += r[i] * r[i];
            }
            num.sqrt()
        };
        let bn = rhs.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
        let r0 = resid(&sol, &mut r);
        if !r0.is_finite() {
            return Err(SecondOrderError::NonFinite);
        }
        ldlt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut r, n, 1),
            Par::Seq,
            MemStack::new(&mut self.mem),
        );
        sol.iter_mut().zip(&r).for_each(|(s, c)| *s += c);
        let mut r2 = vec![0.0; n];
        let r1 = resid(&sol, &mut r2);
        match &self.bases {
            None => d.copy_from_slice(&sol[..nx]),
            Some(bases) => {
                for (v, b) in bases.iter().enumerate() {
                    for c in 0..3 {
                        d[3 * v + c] = (0..b.dim as usize)
                            .map(|a| sol[self.off[v] + a] * b.cols[a][c])
                            .sum();
                    }
                }
            }
        }
        Ok(r1 / bn)
    }
}

/// The elimination order `amd` (position → node) with every constraint node (≥ nx) that comes
/// before all of its unknowns moved to just after the last of them; None when none does (AMD's
/// order is kept as is). Why: LDLᵀ without pivoting meets such a constraint's pivot as the exact
/// zero of the KKT matrix's (2,2) block, and minimum degree readily picks a constraint first when
/// its cell has few unknowns: on a flat-hexagon mesh (`--flat hexagons`, few unknowns per cell)
/// every factorisation hit that zero pivot, so Newton never took a step of its own. Placed after
/// only its first unknown, its pivot −J²/d is nonzero but the elimination grows without bound
/// (measured: relative residuals 1e11); after the last it is the Schur complement of its whole
/// cell. A constraint AMD already puts after some unknown is left in place, so every order that
/// factorised before stays as it was (random shells' collapse paths are sensitive to rounding).
fn constraints_after_their_unknowns(
    amd: &[usize],
    nx: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> Option<(Vec<usize>, Vec<usize>)> {
    let n = amd.len();
    let mut pos = vec![0usize; n];
    for (k, &v) in amd.iter().enumerate() {
        pos[v] = k;
    }
    // First and last positions of a constraint's unknowns (the lower triangle holds constraint
    // rows in the unknowns' columns).
    let mut span = vec![None::<(usize, usize)>; n - nx];
    for j in 0..nx {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i >= nx {
                let s = &mut span[i - nx];
                *s = Some(s.map_or((pos[j], pos[j]), |(f, l)| (f.min(pos[j]), l.max(pos[j]))));
            }
        }
    }
    let late = |c: usize| span[c - nx].filter(|&(f, _)| f > pos[c]).map(|(_, l)| l);
    if !(nx..n).any(|c| late(c).is_some()) {
        return None;
    }
    // Sort key: (position, 0) for a node kept in place, (its last unknown's position, 1) for a
    // moved constraint, so it follows that unknown; ties keep AMD's relative order.
    let mut keyed: Vec<((usize, u8, usize), usize)> = amd
        .iter()
        .map(|&v| {
            let key = match (v >= nx).then(|| late(v)).flatten() {
                Some(p) => (p, 1, pos[v]),
                None => (pos[v], 0, pos[v]),
            };
            (key, v)
        })
        .collect();
    keyed.sort_unstable();
    let fwd: Vec<usize> = keyed.into_iter().map(|(_, v)| v).collect();
    let mut inv = vec![0usize; n];
    for (k, &v) in fwd.iter().enumerate() {
        inv[v] = k;
    }
    Some((fwd, inv))
}

/// y = K x for a symmetric matrix stored as its lower triangle (CSC).
fn kkt_mul(col_ptr: &[usize], row_idx: &[usize], vals: &[f64], x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..col_ptr.len() - 1 {
        for e in col_ptr[j]..col_ptr[j + 1] {
            let i = row_idx[e];
            let v = vals[e];
            y[i] += v * x[j];
            if i != j {
                y[j] += v * x[i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::constraints_after_their_unknowns;

    /// Lower-triangle CSC pattern of a KKT matrix: unknowns 0..nx (diagonal and the given
    /// couplings), constraint rows nx.. in the unknowns' columns.
    fn pattern(nx: usize, nb: usize, jac: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>) {
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for j in 0..nx {
            row_idx.push(j);
            row_idx.extend(jac.iter().filter(|&&(u, _)| u == j).map(|&(_, b)| nx + b));
            col_ptr.push(row_idx.len());
        }
        for b in 0..nb {
            row_idx.push(nx + b);
            col_ptr.push(row_idx.len());
        }
        (col_ptr, row_idx)
    }

    #[test]
    fn a_constraint_before_all_its_unknowns_moves_behind_the_last() {
        // Unknowns 0..4; constraint 4 (body 0) on unknowns 1 and 3; constraint 5 (body 1) on 0.
        let (cp, ri) = pattern(4, 2, &[(1, 0), (3, 0), (0, 1)]);
        // Body 0 first of all (the zero pivot), body 1 after its unknown 0.
        let amd = [4, 2, 1, 0, 5, 3];
        let (fwd, inv) = constraints_after_their_unknowns(&amd, 4, &cp, &ri).expect("moved");
        assert_eq!(fwd, vec![2, 1, 0, 5, 3, 4]);
        for (k, &v) in fwd.iter().enumerate() {
            assert_eq!(inv[v], k);
        }
    }

    #[test]
    fn an_order_with_every_constraint_after_an_unknown_is_kept() {
        let (cp, ri) = pattern(4, 2, &[(1, 0), (3, 0), (0, 1)]);
        // Body 0 after unknown 1 (not after 3): it factorises, so it stays.
        assert!(constraints_after_their_unknowns(&[1, 4, 2, 0, 5, 3], 4, &cp, &ri).is_none());
    }
}
