//! The sparse Gram matrix G = J Jᵀ of the constraint gradients (CSR with the pattern fixed by
//! the Jacobian's: bodies couple only through shared points) and Jacobi-preconditioned conjugate
//! gradients for G x = b.

use super::{V3, dotv};

pub struct Gram {
    rowptr: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
    diag: Vec<usize>,
    /// (position in `val`, Jacobian entry of row c, Jacobian entry of row d) per shared point.
    terms: Vec<(usize, usize, usize)>,
}

impl Gram {
    /// The pattern of J Jᵀ for a Jacobian with body b's entries `off[b]..off[b+1]` at `point[e]`.
    pub fn new(off: &[usize], point: &[usize], n_points: usize) -> Self {
        let nb = off.len() - 1;
        let mut point_entries: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n_points];
        for b in 0..nb {
            for e in off[b]..off[b + 1] {
                point_entries[point[e]].push((b, e));
            }
        }
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nb];
        for ents in &point_entries {
            for &(c, _) in ents {
                for &(d, _) in ents {
                    adj[c].push(d);
                }
            }
        }
        let mut rowptr = vec![0];
        let mut col = Vec::new();
        for (b, a) in adj.iter_mut().enumerate() {
            // A body without entries still gets its diagonal.
            a.push(b);
            a.sort_unstable();
            a.dedup();
            col.extend_from_slice(a);
            rowptr.push(col.len());
        }
        let pos = |c: usize, d: usize| {
            rowptr[c]
                + col[rowptr[c]..rowptr[c + 1]]
                    .binary_search(&d)
                    .expect("in pattern")
        };
        let mut terms = Vec::new();
        for ents in &point_entries {
            for &(c, ec) in ents {
                for &(d, ed) in ents {
                    terms.push((pos(c, d), ec, ed));
                }
            }
        }
        terms.sort_unstable();
        let diag = (0..nb).map(|c| pos(c, c)).collect();
        let nnz = col.len();
        Self {
            rowptr,
            col,
            val: vec![0.0; nnz],
            diag,
            terms,
        }
    }

    /// G's values from the Jacobian's.
    pub fn assemble(&mut self, jac: &[V3]) {
        self.val.iter_mut().for_each(|v| *v = 0.0);
        for &(p, ec, ed) in &self.terms {
            let (a, b) = (jac[ec], jac[ed]);
            self.val[p] += a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        }
    }

    /// y = G x.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        for r in 0..self.rowptr.len() - 1 {
            let mut s = 0.0;
            for e in self.rowptr[r]..self.rowptr[r + 1] {
                s += self.val[e] * x[self.col[e]];
            }
            y[r] = s;
        }
    }

    /// Jacobi-preconditioned CG for G x = b, warm-started from x, to relative residual `rtol`
    /// (at most 10 n + 100 iterations; stops early on a non-positive curvature). Returns the
    /// iteration count.
    pub fn solve(&self, b: &[f64], x: &mut [f64], rtol: f64) -> usize {
        let n = b.len();
        let bn = dotv(b, b).sqrt();
        if bn == 0.0 {
            x.iter_mut().for_each(|v| *v = 0.0);
            return 0;
        }
        // A body whose volume does not depend on x (no entries) has a zero diagonal.
        let dinv: Vec<f64> = self
            .diag
            .iter()
            .map(|&p| {
                if self.val[p] > 0.0 {
                    1.0 / self.val[p]
                } else {
                    1.0
                }
            })
            .collect();
        let mut r = vec![0.0; n];
        self.mul(x, &mut r);
        for i in 0..n {
            r[i] = b[i] - r[i];
        }
        let mut z: Vec<f64> = (0..n).map(|i| r[i] * dinv[i]).collect();
        let mut p = z.clone();
        let mut rz = dotv(&r, &z);
        let mut q = vec![0.0; n];
        let max_it = 10 * n + 100;
        for it in 0..max_it {
            if dotv(&r, &r).sqrt() <= rtol * bn {
                return it;
            }
            self.mul(&p, &mut q);
            let pq = dotv(&p, &q);
            if !(pq > 0.0) {
                return it;
            }
            let alpha = rz / pq;
            for i in 0..n {
                x[i] += alpha * p[i];
                r[i] -= alpha * q[i];
                z[i] = r[i] * dinv[i];
            }
            let rz_new = dotv(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                p[i] = z[i] + beta * p[i];
            }
        }
        max_it
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three bodies on a chain of four points: G from the pattern equals J Jᵀ computed densely,
    /// and CG solves G x = b to the tolerance (checked against the residual, not CG's own test).
    #[test]
    fn gram_and_cg_match_a_dense_computation() {
        let off = [0, 2, 4, 6];
        let point = [0, 1, 1, 2, 2, 3];
        let jac: Vec<V3> = vec![
            [1.0, 0.2, -0.3],
            [0.5, -1.0, 0.1],
            [0.3, 0.7, 0.2],
            [-0.4, 0.1, 0.9],
            [0.6, -0.2, 0.4],
            [0.1, 0.8, -0.5],
        ];
        let mut g = Gram::new(&off, &point, 4);
        g.assemble(&jac);
        // Dense J (3 × 12).
        let mut dense = [[0.0; 12]; 3];
        for b in 0..3 {
            for e in off[b]..off[b + 1] {
                for a in 0..3 {
                    dense[b][3 * point[e] + a] += jac[e][a];
                }
            }
        }
        let x = [0.3, -1.2, 0.7];
        let mut y = [0.0; 3];
        g.mul(&x, &mut y);
        for r in 0..3 {
            let want: f64 = (0..3)
                .map(|c| (0..12).map(|k| dense[r][k] * dense[c][k]).sum::<f64>() * x[c])
                .sum();
            assert!((y[r] - want).abs() < 1e-14, "row {r}: {} vs {want}", y[r]);
        }
        let b = [1.0, -2.0, 0.5];
        let mut sol = [0.0; 3];
        let its = g.solve(&b, &mut sol, 1e-14);
        assert!(its > 0 && its <= 130);
        g.mul(&sol, &mut y);
        for r in 0..3 {
            assert!((y[r] - b[r]).abs() < 1e-12, "residual row {r}");
        }
        // A zero right-hand side gives zero, whatever the warm start.
        let mut w = [5.0, 5.0, 5.0];
        assert_eq!(g.solve(&[0.0; 3], &mut w, 1e-14), 0);
        assert_eq!(w, [0.0; 3]);
    }
}
