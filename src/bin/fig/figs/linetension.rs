//! `fig:energy_landscapes_linetension`: ΔE landscapes of the screened pentagon (Γ = 0.6,
//! R_bg/h̃ = 5) with an apical line tension τ (E_line = n τ a), ΔE relative to each landscape's own
//! VM minimum (the vertex-line minimum including E_line).

use super::finish;
use super::landscapes::{LandscapeTables, draw_landscape};
use crate::out::R;
use crate::plot::{self, Draw};
use crate::{Ctx, Outcome};
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::solve;
use plotters::coord::Shift;
use plotters::prelude::*;

const STEM: &str = "fig_energy_landscapes_linetension";
const TAUS: [f64; 3] = [0.0, 0.1, 0.2];

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let mut lt = LandscapeTables::new(STEM);
    for (k, &tau) in TAUS.iter().enumerate() {
        let mut spec = SceneSpec::new(SceneKind::Line, 5, 0.6)?;
        spec.rbg_over_h = Some(5.0);
        spec.tau = tau;
        let scene = Scene::new(spec)?;
        let vm = solve::vm_reference(&scene)?;
        lt.add(["a", "b", "c"][k], tau, &scene, ctx.n(201, 31), vm.energy)?;
    }
    let fig = Fig { lt };
    finish(ctx, STEM, &[&fig.lt.grid, &fig.lt.marks], &fig)
}

struct Fig {
    lt: LandscapeTables,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (2100, 760)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let areas = plot::grid(
            root,
            "fig:energy_landscapes_linetension — screened pentagon, Γ = 0.6, R_bg/h~ = 5, apical line tension τ (ΔE from each VM minimum)",
            1,
            3,
        )?;
        for (k, &tau) in TAUS.iter().enumerate() {
            let p = ["a", "b", "c"][k];
            draw_landscape(
                &areas[k],
                &self.lt,
                p,
                &format!("τ = {tau} (units of Γ_l V^{{1/3}})"),
            )?;
        }
        Ok(())
    }
}
