//! The L-BFGS memory shared by the VM and BVM minimisers (`shell::minimise`, `bvm::minimise`):
//! the last m step pairs (s, y) and the two-loop recursion for d = −H p. Both minimisers apply it
//! to projected gradients and project d back onto the constraints' tangent space themselves.

use std::collections::VecDeque;

pub(crate) fn dotv(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Step pairs (s, y) with ρ = 1/(s·y), at most `cap` of them.
pub(crate) struct Memory {
    s: VecDeque<Vec<f64>>,
    y: VecDeque<Vec<f64>>,
    rho: VecDeque<f64>,
    alpha: Vec<f64>,
    cap: usize,
}

impl Memory {
    pub(crate) fn new(cap: usize) -> Self {
        let cap = cap.max(1);
        Self {
            s: VecDeque::new(),
            y: VecDeque::new(),
            rho: VecDeque::new(),
            alpha: vec![0.0; cap],
            cap,
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.s.is_empty()
    }

    pub(crate) fn clear(&mut self) {
        self.s.clear();
        self.y.clear();
        self.rho.clear();
    }

    /// Keep the pair from x to x_new (gradients p, p_new) if its curvature s·y is positive
    /// enough, dropping the oldest pair when full.
    pub(crate) fn push(&mut self, x_new: &[f64], x: &[f64], p_new: &[f64], p: &[f64]) {
        let s: Vec<f64> = x_new.iter().zip(x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = p_new.iter().zip(p).map(|(a, b)| a - b).collect();
        let sy = dotv(&s, &y);
        if sy > 1e-14 * dotv(&s, &s).sqrt() * dotv(&y, &y).sqrt() {
            if self.s.len() == self.cap {
                self.s.pop_front();
                self.y.pop_front();
                self.rho.pop_front();
            }
            self.s.push_back(s);
            self.y.push_back(y);
            self.rho.push_back(1.0 / sy);
        }
    }

    /// Two-loop recursion: d = −H p, H the inverse-Hessian estimate (scaled by s·y/y·y of the
    /// newest pair; the identity with an empty memory).
    pub(crate) fn direction(&mut self, p: &[f64], d: &mut [f64]) {
        d.copy_from_slice(p);
        let m = self.s.len();
        for i in (0..m).rev() {
            let a = self.rho[i] * dotv(&self.s[i], d);
            self.alpha[i] = a;
            d.iter_mut()
                .zip(&self.y[i])
                .for_each(|(di, yi)| *di -= a * yi);
        }
        if m > 0 {
            let (s, y) = (&self.s[m - 1], &self.y[m - 1]);
            let gam = dotv(s, y) / dotv(y, y);
            d.iter_mut().for_each(|v| *v *= gam);
        }
        for i in 0..m {
            let b = self.rho[i] * dotv(&self.y[i], d);
            let a = self.alpha[i];
            d.iter_mut()
                .zip(&self.s[i])
                .for_each(|(di, si)| *di += (a - b) * si);
        }
        d.iter_mut().for_each(|v| *v = -*v);
    }
}
