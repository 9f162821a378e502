//! `fig:extrusion_comparison_mean_field_VM` (b, c): the tip-vm defect model. (b) E_tot vs δ/2 for
//! several Γ (R_B minimised at each δ/2) with the volume bound (the vertex line's end); (c) δ/2 and
//! the apical/basal area ratio of the minimum vs Γ for the defect model and the spherical-cap model
//! (ρ = 0), with VM-shell symbols from data/vm_shells_tipvm.csv when that file exists.

use super::{deg, finish, linspace};
use crate::out::{Cell, R, Table, read_csv};
use crate::plot::{self, Draw, LinePanel, PALETTE, RefLine, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::continuum::scene::{Scene, SceneKind, SceneSpec};
use bubbly::continuum::{products, solve};
use bubbly::params::{KIco, Options};
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;

const STEM: &str = "fig_extrusion_comparison_mean_field_VM";
const GAMMAS_B: [f64; 6] = [0.6, 0.8, 1.0, 1.2, 1.4, 1.6];
pub const VM_SHELLS: &str = "vm_shells_tipvm.csv";

pub fn run(ctx: &Ctx) -> R<Outcome> {
    // (b) energy curves.
    let mut tb = Table::new(
        STEM,
        &[
            "gamma",
            "kind",
            "half_angle_deg",
            "energy",
            "energy_rel_min",
        ],
    );
    let nb = ctx.n(161, 21);
    let curves: Vec<R<Vec<Vec<Cell>>>> = GAMMAS_B
        .par_iter()
        .map(|&g| -> R<Vec<Vec<Cell>>> {
            let sc = Scene::new(SceneSpec::new(SceneKind::TipVm, 5, g)?)?;
            let vm = solve::vm_reference(&sc)?;
            let top = sc.half_angle_max();
            let mut rows = Vec::new();
            for h in linspace(0.0, top, nb) {
                if let Ok(e) = sc.energy(h, 0.0) {
                    rows.push(vec![
                        g.into(),
                        "curve".into(),
                        deg(h).into(),
                        e.into(),
                        (e - vm.energy).into(),
                    ]);
                }
            }
            rows.push(vec![
                g.into(),
                "minimum".into(),
                deg(vm.half_angle).into(),
                vm.energy.into(),
                Cell::Num(0.0),
            ]);
            // The volume bound: the vertex line's end, where it comes before the cone's θ_B.
            let vol = sc.cell.max_half_angle();
            if vol < sc.theta_b
                && let Ok(e) = sc.energy(vol, 0.0)
            {
                rows.push(vec![
                    g.into(),
                    "volume_bound".into(),
                    deg(vol).into(),
                    e.into(),
                    (e - vm.energy).into(),
                ]);
            }
            Ok(rows)
        })
        .collect();
    for c in curves {
        for r in c? {
            tb.push(r);
        }
    }
    // (c) over Γ.
    let gammas = linspace(0.3, 2.5, ctx.n(89, 8));
    let defect = products::tipvm_gamma_sweep(5, &gammas, Options::default())?;
    // The literal reading (no k_ico correction), for comparison with the default.
    let alt_opts = Options {
        k_ico: KIco::Off,
        ..Options::default()
    };
    let alt = products::tipvm_gamma_sweep(5, &gammas, alt_opts)?;
    let cap = products::spherical_cap_gamma_sweep(5, &gammas, Options::default())?;
    let mut tc = Table::new(
        format!("{STEM}-gamma"),
        &[
            "gamma",
            "defect_half_angle_deg",
            "defect_area_ratio",
            "defect_collapsed",
            "cap_half_angle_deg",
            "cap_area_ratio",
            "cap_r_b",
            "defect_literal_half_angle_deg",
            "defect_literal_area_ratio",
        ],
    );
    for (((g, d), c), b) in gammas.iter().zip(&defect).zip(&cap).zip(&alt) {
        tc.push(vec![
            (*g).into(),
            deg(d.half_angle).into(),
            d.area_ratio.into(),
            d.collapsed.into(),
            deg(c.half_angle).into(),
            c.area_ratio.into(),
            c.r_b.into(),
            deg(b.half_angle).into(),
            b.area_ratio.into(),
        ]);
    }
    let collapse =
        solve::vm_collapse_gamma(&SceneSpec::new(SceneKind::TipVm, 5, 1.0)?, 0.3, 3.0, 1e-4).ok();
    let mut tm = Table::new(format!("{STEM}-marks"), &["kind", "gamma"]);
    if let Some(gc) = collapse {
        tm.push(vec!["defect_model_face_collapse".into(), gc.into()]);
    }
    // VM-shell symbols (another program's output), copied into our own table when present.
    let mut ts = Table::new(
        format!("{STEM}-vm_shells"),
        &[
            "t1",
            "t2",
            "gamma",
            "half_angle_deg",
            "area_ratio",
            "converged",
        ],
    );
    let shells = ctx.data_dir.join(VM_SHELLS);
    let mut note = None;
    if shells.exists() {
        match read_shells(&shells, &mut ts) {
            Ok(()) => {}
            Err(e) => note = Some(format!("{VM_SHELLS} unreadable: {e}")),
        }
    }
    if let Some(n) = &note {
        eprintln!("fig: warning: {n}; VM-shell symbols skipped");
    }
    let fig = Fig { tb, tc, tm, ts };
    let mut tables = vec![&fig.tb, &fig.tc, &fig.tm];
    if !fig.ts.rows.is_empty() {
        tables.push(&fig.ts);
    }
    finish(ctx, STEM, &tables, &fig)
}

fn read_shells(path: &std::path::Path, ts: &mut Table) -> R<()> {
    let (header, rows) = read_csv(path)?;
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("no column {name}"))
    };
    let (i1, i2, ig, ih, ir) = (
        col("t1")?,
        col("t2")?,
        col("gamma")?,
        col("pentagon_half_angle_deg")?,
        col("pentagon_area_ratio")?,
    );
    // Optional: whether the discrete minimiser converged (unconverged shells are not plotted).
    let ic = header.iter().position(|h| h == "converged");
    for r in rows {
        let num = |i: usize| {
            r.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|x| x.is_finite())
        };
        let converged = ic
            .and_then(|i| r.get(i))
            .is_none_or(|s| matches!(s.to_ascii_lowercase().as_str(), "true" | "1" | "yes"));
        if let (Some(t1), Some(t2), Some(g)) = (num(i1), num(i2), num(ig)) {
            ts.push(vec![
                t1.into(),
                t2.into(),
                g.into(),
                num(ih).into(),
                num(ir).into(),
                converged.into(),
            ]);
        }
    }
    Ok(())
}

struct Fig {
    tb: Table,
    tc: Table,
    tm: Table,
    ts: Table,
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        (2100, 720)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let areas = plot::grid(
            root,
            "fig:extrusion_comparison_mean_field_VM — VM defect cell (flat faces) at an icosahedral tip",
            1,
            3,
        )?;
        let mut series = Vec::new();
        for (k, g) in GAMMAS_B.iter().enumerate() {
            let rows = self
                .tb
                .rows
                .iter()
                .filter(|r| r[0] == Cell::Num(*g))
                .cloned()
                .collect();
            let t = Table {
                rows,
                ..self.tb.clone()
            };
            let color = PALETTE[k % PALETTE.len()];
            series.push(Series::new(
                format!("Γ = {g}"),
                t.filter("kind", "curve").xy("half_angle_deg", "energy"),
                color,
                Style::Solid,
            ));
            series.push(Series::new(
                "",
                t.filter("kind", "minimum").xy("half_angle_deg", "energy"),
                color,
                Style::Markers(0),
            ));
        }
        series.push(Series::new(
            "volume bound (vertex line's end)",
            self.tb
                .filter("kind", "volume_bound")
                .xy("half_angle_deg", "energy"),
            RGBColor(110, 110, 110),
            Style::Markers(3),
        ));
        series.push(Series::new(
            "",
            self.tb
                .filter("kind", "volume_bound")
                .xy("half_angle_deg", "energy"),
            RGBColor(110, 110, 110),
            Style::Dotted,
        ));
        let b = LinePanel {
            title: "(b) E_tot vs δ/2 (R_B minimised; circles: minima)".into(),
            x_label: "half opening angle δ/2 (degrees)".into(),
            y_label: "E_tot, log R term dropped (units of Γ_l V^{2/3})".into(),
            series,
            legend: Some(SeriesLabelPosition::UpperLeft),
            headroom: 0.35,
            ..Default::default()
        };
        plot::line_panel(&areas[0], &b)?;
        let refs: Vec<RefLine> = self
            .tm
            .filter("kind", "defect_model_face_collapse")
            .f("gamma")
            .into_iter()
            .map(|g| RefLine {
                vertical: true,
                at: g,
                label: format!("apical face collapses (default reading), Γ = {g:.3}"),
                color: RGBColor(120, 120, 120),
            })
            .collect();
        let def = format!(
            "defect model (δ/2 free; k_ico: {:?})",
            Options::default().k_ico
        );
        let alt = "defect model, literal (k_ico off)";
        let cap = "spherical-cap model (ρ = 0)";
        let mut ang = vec![
            Series::new(
                def.clone(),
                self.tc.xy("gamma", "defect_half_angle_deg"),
                PALETTE[0],
                Style::Solid,
            ),
            Series::new(
                alt,
                self.tc.xy("gamma", "defect_literal_half_angle_deg"),
                PALETTE[5],
                Style::Solid,
            ),
            Series::new(
                cap,
                self.tc.xy("gamma", "cap_half_angle_deg"),
                PALETTE[1],
                Style::Dashed,
            ),
        ];
        let mut ratio = vec![
            Series::new(
                def,
                self.tc.xy("gamma", "defect_area_ratio"),
                PALETTE[0],
                Style::Solid,
            ),
            Series::new(
                alt,
                self.tc.xy("gamma", "defect_literal_area_ratio"),
                PALETTE[5],
                Style::Solid,
            ),
            Series::new(
                cap,
                self.tc.xy("gamma", "cap_area_ratio"),
                PALETTE[1],
                Style::Dashed,
            ),
        ];
        // One symbol per Caspar–Klug shell size.
        let mut sizes: Vec<(f64, f64)> = self.ts.xy("t1", "t2");
        sizes.sort_by(|a, b| a.partial_cmp(b).unwrap());
        sizes.dedup();
        for (k, (t1, t2)) in sizes.iter().enumerate() {
            let rows = self
                .ts
                .rows
                .iter()
                .filter(|r| {
                    r[0] == Cell::Num(*t1) && r[1] == Cell::Num(*t2) && r[5] == Cell::Num(1.0)
                })
                .cloned()
                .collect();
            let t = Table {
                rows,
                ..self.ts.clone()
            };
            let color = PALETTE[(k + 2) % PALETTE.len()];
            let label = format!("VM shell ({t1}, {t2}), converged");
            ang.push(Series::new(
                label.clone(),
                t.xy("gamma", "half_angle_deg"),
                color,
                Style::Markers((k % 4) as u8),
            ));
            ratio.push(Series::new(
                label,
                t.xy("gamma", "area_ratio"),
                color,
                Style::Markers((k % 4) as u8),
            ));
        }
        let x = "tension Γ = Γ_a = Γ_b (units of Γ_l)";
        let c1 = LinePanel {
            title: "(c, top) opening angle of the minimum".into(),
            x_label: x.into(),
            y_label: "δ/2 (degrees)".into(),
            series: ang,
            ref_lines: refs.clone(),
            legend: Some(SeriesLabelPosition::UpperLeft),
            headroom: 0.4,
            ..Default::default()
        };
        plot::line_panel(&areas[1], &c1)?;
        let c2 = LinePanel {
            title: "(c, bottom) apical/basal face area ratio".into(),
            x_label: x.into(),
            y_label: "A_apical / A_basal = a²/b²".into(),
            series: ratio,
            ref_lines: refs,
            legend: Some(SeriesLabelPosition::UpperRight),
            headroom: 0.4,
            ..Default::default()
        };
        plot::line_panel(&areas[2], &c2)
    }
}
