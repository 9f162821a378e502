//! The VM shell as a [`constrained::Problem`]: energy (`super::energy`, paper `sec:bvm`'s
//! E = Σ Γ_a A_a + Γ_b A_b + ½ Γ_l A_l with every polygon triangulated around its corners' mean)
//! at V_c = V₀ for every cell. The minimisation itself (L-BFGS on the constraint manifold) is
//! [`constrained::minimise`], shared with the BVM.

use super::energy::{VolumeJacobian, energy_grad, volumes_jacobian};
use super::mesh::Shell;
use crate::constrained::{self, Control, Progress, Report, Session, SolverOptions, V3};

/// The VM shell at fixed cell volumes, as the constrained minimiser sees it.
pub struct VmProblem<'a> {
    shell: &'a Shell,
    jac: VolumeJacobian,
}

impl<'a> VmProblem<'a> {
    pub fn new(shell: &'a Shell) -> Self {
        Self {
            shell,
            jac: VolumeJacobian::new(shell),
        }
    }
}

impl constrained::Problem for VmProblem<'_> {
    fn n_dof(&self) -> usize {
        self.shell.x.len()
    }

    fn jacobian_pattern(&self) -> (&[usize], &[usize]) {
        (&self.jac.offset, &self.jac.vert)
    }

    fn targets(&self) -> Vec<f64> {
        vec![self.shell.target_volume; self.shell.n_cells()]
    }

    fn energy_grad(&mut self, x: &[f64], g: &mut [f64]) -> f64 {
        energy_grad(self.shell, x, g)
    }

    fn constraints(&mut self, x: &[f64], values: &mut [f64], jac: Option<&mut [V3]>) {
        volumes_jacobian(self.shell, x, &mut self.jac, values);
        if let Some(out) = jac {
            out.copy_from_slice(&self.jac.val);
        }
    }

    /// The first lateral face's apical edge (CK and random shells have near-uniform edges).
    fn step_scale(&self, x: &[f64]) -> f64 {
        let l = &self.shell.laterals[0];
        let (a, b) = (
            self.shell.apical(l.corners[0]),
            self.shell.apical(l.corners[1]),
        );
        ((x[3 * a] - x[3 * b]).powi(2)
            + (x[3 * a + 1] - x[3 * b + 1]).powi(2)
            + (x[3 * a + 2] - x[3 * b + 2]).powi(2))
        .sqrt()
    }
}

/// Minimise the shell's energy at V_c = target_volume for every cell; updates `shell.x`.
/// `opts` usually starts from [`SolverOptions::vm`].
pub fn minimise(shell: &mut Shell, opts: &SolverOptions) -> constrained::Result<Report> {
    minimise_observed(shell, opts, &mut |_| Control::Continue)
}

/// [`minimise`] with an observer after every accepted step (progress, checkpoints; it may stop
/// the run).
pub fn minimise_observed(
    shell: &mut Shell,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&Progress<'_>) -> Control,
) -> constrained::Result<Report> {
    let mut x = shell.x.clone();
    let rep = constrained::minimise(
        &mut VmProblem::new(shell),
        &mut x,
        opts,
        Session {
            observer,
            workspace: &mut None,
            resume: None,
        },
    );
    shell.x = x;
    rep
}

/// Smallest apical or basal polygon area at x (a collapsed face signals a non-smooth minimum).
pub fn smallest_face_area(shell: &Shell, x: &[f64]) -> f64 {
    let mut amin = f64::INFINITY;
    for c in 0..shell.n_cells() {
        for f in [shell.apical_face(c), shell.basal_face(c)] {
            amin = amin.min(super::energy::face_area(x, &f, 1.0, None));
        }
    }
    amin
}
