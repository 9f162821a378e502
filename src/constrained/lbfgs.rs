//! The L-BFGS memory of the driver: the last m step pairs (s, y) and the two-loop recursion for
//! d = −H p. The driver applies it to projected gradients and projects d back onto the tangent
//! space itself. Serialisable, so a checkpoint carries it.

use super::dotv;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Step pairs (s, y) with ρ = 1/(s·y), at most `cap` of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Memory {
    s: VecDeque<Vec<f64>>,
    y: VecDeque<Vec<f64>>,
    rho: VecDeque<f64>,
    alpha: Vec<f64>,
    cap: usize,
}

impl Memory {
    pub fn new(cap: usize) -> Self {
        let cap = cap.max(1);
        Self {
            s: VecDeque::new(),
            y: VecDeque::new(),
            rho: VecDeque::new(),
            alpha: vec![0.0; cap],
            cap,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.s.is_empty()
    }

    pub fn clear(&mut self) {
        self.s.clear();
        self.y.clear();
        self.rho.clear();
    }

    /// Keep the pair from x to x_new (gradients p, p_new) if its curvature s·y is positive
    /// enough, dropping the oldest pair when full.
    pub fn push(&mut self, x_new: &[f64], x: &[f64], p_new: &[f64], p: &[f64]) {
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
    pub fn direction(&mut self, p: &[f64], d: &mut [f64]) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The two-loop matrix H satisfies the newest secant equation H y = s (so the direction
    /// for y is −s) and is positive definite (every direction descends).
    #[test]
    fn direction_keeps_the_secant_equation() {
        let a = [[3.0, 0.5, 0.0], [0.5, 2.0, 0.3], [0.0, 0.3, 1.0]];
        let grad = |x: &[f64]| -> Vec<f64> {
            (0..3)
                .map(|i| (0..3).map(|j| a[i][j] * x[j]).sum())
                .collect()
        };
        let mut m = Memory::new(5);
        let mut x = vec![1.0, -1.0, 0.5];
        let (mut s_last, mut y_last) = (vec![], vec![]);
        for step in [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.05, 0.0, -0.3]] {
            let xn: Vec<f64> = x.iter().zip(&step).map(|(a, b)| a + b).collect();
            m.push(&xn, &x, &grad(&xn), &grad(&x));
            s_last = step.to_vec();
            y_last = grad(&step);
            x = xn;
        }
        let mut d = vec![0.0; 3];
        m.direction(&y_last, &mut d);
        for i in 0..3 {
            assert!(
                (d[i] + s_last[i]).abs() < 1e-12,
                "component {i}: {} vs {}",
                d[i],
                -s_last[i]
            );
        }
        for g in [[1.0, 0.0, 0.0], [0.3, -2.0, 0.7], [0.0, 0.1, 5.0]] {
            m.direction(&g, &mut d);
            assert!(dotv(&g, &d) < 0.0);
        }
        // A pair with non-positive curvature is not kept.
        let before = m.clone();
        m.push(
            &[0.0, 0.0, 0.0],
            &[1.0, 0.0, 0.0],
            &[1.0, 0.0, 0.0],
            &[0.0, 0.0, 0.0],
        );
        assert_eq!(m, before);
    }
}
