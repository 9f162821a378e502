//! The BVM panels (g–i) of `fig:energy_landscapes_extrusion`: a Caspar–Klug shell with
//! interfacial bending κ_if = 5 against Γ = Γ_a = Γ_b, on the hexagons (the paper's reading) and
//! on every cell (the other reading its sentence admits). The paper's shell is (12,0); this one is
//! (4,0), whose level 1 converges in 10 s–4 min per Γ, where a (12,0) level 1 takes 15–25 min
//! (docs/shells.md, "Row 20"). (g, g′) cross sections through a pentagon at every Γ run (0.5 …
//! 1.0; the claims table decides row 20 per Γ); (h) the opening angles, (i) the pentagons' outer
//! (basal) and (i′) luminal (apical) interface areas, BVM against the VM start.
//!
//! The sections are true planar cuts of the BVM mesh (`bubbly::render::section`): the plane holds
//! the pentagon's axis and a fixed direction, every cell cut inside the window is a filled polygon
//! in its class colour, outlined by interface (basal thick, apical dashed, lateral thin).

use super::finish;
use super::shells::{self, HEX, Model, PENT, Runs, cell_axis, class_rgb};
use crate::out::{R, Table};
use crate::plot::{self, Draw, LinePanel, Series, Style};
use crate::{Ctx, Outcome};
use bubbly::bvm::mesh::{BodyKind, FaceKind};
use bubbly::pipeline::{CellSet, Method, RunResult, RunSpec, ShellSpec, rebuild_mesh};
use bubbly::render::section::{Plane, clip_polygon, clip_polyline, section};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

const STEM: &str = "fig_energy_landscapes_extrusion_bvm";
const KAPPA: f64 = 5.0;

/// The (T1, 0) shell's size.
fn t1(ctx: &Ctx) -> u32 {
    if ctx.quick { 2 } else { 4 }
}

/// Where κ_if acts: the paper's sentence admits both readings, so both are run.
#[derive(Clone, Copy, PartialEq)]
enum Reading {
    /// The paper's: κ_if on the hexagons only, the pentagon "a bubbly cell surrounded by VM cells".
    Hexagons,
    /// κ_if on every cell, the pentagons included.
    All,
}

impl Reading {
    fn cells(self) -> CellSet {
        match self {
            Reading::Hexagons => CellSet::Hexagons,
            Reading::All => CellSet::All,
        }
    }
    /// The CSV label.
    fn label(self) -> &'static str {
        match self {
            Reading::Hexagons => "hexagons",
            Reading::All => "all",
        }
    }
    /// The sections' panel letter.
    fn panel(self) -> &'static str {
        match self {
            Reading::Hexagons => "(g)",
            Reading::All => "(g′)",
        }
    }
    fn words(self) -> &'static str {
        match self {
            Reading::Hexagons => "κ_if on the hexagons",
            Reading::All => "κ_if on every cell",
        }
    }
}

const READINGS: [Reading; 2] = [Reading::Hexagons, Reading::All];

/// Where level 1 starts. Level 0 decides which luminal faces are contracted, and a contracted
/// face does not reopen, so the paper's reading is run from both starts and the lower converged
/// minimum is drawn ((4,0), Γ = 0.6: the flat start's shut minimum lies 0.118 above the VM start's
/// open one; from Γ = 0.7 on the flat start's is the lower; docs/shells.md, "Two starts").
#[derive(Clone, Copy, PartialEq)]
enum Start {
    /// Level 0 with the stiffened cells flat (κ_if → ∞), curved before refining.
    Flat,
    /// Level 0 the VM (every cell flat), every cell curved before refining.
    Vm,
}

impl Start {
    fn label(self) -> &'static str {
        match self {
            Start::Flat => "flat-stiffened",
            Start::Vm => "vm",
        }
    }
}

/// The starts a reading is run from: on every cell the flat start is the VM already.
fn starts(reading: Reading) -> &'static [Start] {
    match reading {
        Reading::Hexagons => &[Start::Flat, Start::Vm],
        Reading::All => &[Start::Vm],
    }
}

/// The index of the lower converged minimum among the starts' runs (converged, energy); with none
/// converged, 0: the first start's run.
fn lower_converged(runs: impl Iterator<Item = (bool, f64)>) -> usize {
    runs.enumerate()
        .filter(|(_, (converged, _))| *converged)
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .map_or(0, |(i, _)| i)
}

fn gammas(ctx: &Ctx) -> Vec<f64> {
    if ctx.quick {
        vec![0.5, 0.7, 1.0]
    } else {
        vec![0.5, 0.7, 0.6, 1.0, 0.8, 0.9]
    }
}

/// The run at one Γ = Γ_a = Γ_b and reading, BVM level 1. Bending on level 0's fans (one bending
/// point per face) ran away or crept at (12,0); so level 0 is the κ_if → ∞ limit (the stiffened
/// cells flat, `RunSpec::flat_below`), turned curved before refining, and level 1 minimised at
/// κ_if under the averaged rounds, 60 Newton steps per round.
fn spec(ctx: &Ctx, g: f64, reading: Reading, start: Start) -> RunSpec {
    let mut s = RunSpec::new(ShellSpec::CasparKlug { t1: t1(ctx), t2: 0 }, g, 1);
    shells::limits(ctx, &mut s);
    s.kappa = KAPPA;
    s.bending_cells = reading.cells();
    s.flat = match start {
        Start::Flat => reading.cells(),
        Start::Vm => CellSet::All,
    };
    s.flat_below = Some(1);
    // From this flat start: κ_if at once, 60 Newton steps per averaged round (under the
    // ramp Γ = 0.5 stopped unconverged, |p| = 92 after 1025 s; docs/shells.md, "Model (b)").
    s.bending_defaults();
    // L-BFGS (the default's first phase) diverges with bending here.
    s.method = Method::Newton;
    s.tol = 1e-6;
    if !ctx.quick {
        // The converged (4,0) stages took ≤ 470 Newton steps (Γ = 0.6, level 1, 159 s).
        s.max_iter = 1500;
        s.max_seconds = Some(3600.0);
    }
    s
}

fn what(g: f64, reading: Reading, start: Start) -> String {
    match (reading, start) {
        (Reading::Hexagons, Start::Flat) => format!("{STEM} (Γ = {g})"),
        (Reading::Hexagons, Start::Vm) => format!("{STEM} (Γ = {g}, from the VM)"),
        (Reading::All, _) => format!("{STEM} (Γ = {g}, κ_if on every cell)"),
    }
}

/// Every run: the paper's reading first (the pool runs the list from both ends), the panels' Γ
/// first within each.
pub fn runs(ctx: &Ctx) -> Runs {
    READINGS
        .iter()
        .flat_map(|&rd| {
            starts(rd)
                .iter()
                .flat_map(move |&st| gammas(ctx).into_iter().map(move |g| (g, rd, st)))
        })
        .map(|(g, rd, st)| (what(g, rd, st), spec(ctx, g, rd, st)))
        .collect()
}

pub fn run(ctx: &Ctx) -> R<Outcome> {
    let t1 = t1(ctx);
    let mut t = Table::new(
        STEM,
        &[
            "t1",
            "t2",
            "n_cells",
            "level",
            "kappa_if",
            "kappa_if_cells",
            "gamma",
            "pentagon_half_angle_deg_vm",
            "pentagon_half_angle_deg_bvm",
            "hexagon_half_angle_deg_vm",
            "hexagon_half_angle_deg_bvm",
            "pentagon_outer_area_vm",
            "pentagon_outer_area_bvm",
            "pentagon_luminal_area_bvm",
            "vm_converged",
            "bvm_converged",
            "start",
            "bvm_energy",
            "other_start_bvm_energy",
            "other_start_converged",
            "message",
        ],
    );
    let mut sec_t = Table::new(format!("{STEM}-sections"), SECTION_COLUMNS);
    let mut pics = Vec::new();
    let mut cuts = Vec::new();
    let mut level = 0;
    let mut gs = gammas(ctx);
    gs.sort_by(f64::total_cmp);
    for rd in READINGS {
        for &g in &gs {
            let mut tried = Vec::new();
            for &st in starts(rd) {
                let s = spec(ctx, g, rd, st);
                level = s.level;
                tried.push((st, shells::get(ctx, &what(g, rd, st), &s)?));
            }
            let best = lower_converged(tried.iter().map(|(_, r)| (r.converged, r.bvm.energy)));
            let (start, r) = tried.remove(best);
            let other = tried.pop().map(|(_, r)| r);
            let vm = r.vm_side()?;
            let (p5v, p5b) = (vm.class(5), r.bvm.class(5));
            let (p6v, p6b) = (vm.class(6), r.bvm.class(6));
            t.push(vec![
                (t1 as f64).into(),
                0.0.into(),
                (r.n_cells as f64).into(),
                (r.spec.level as f64).into(),
                KAPPA.into(),
                rd.label().into(),
                g.into(),
                p5v.as_ref().map(|c| c.half_angle_deg_mean).into(),
                p5b.as_ref().map(|c| c.half_angle_deg_mean).into(),
                p6v.as_ref().map(|c| c.half_angle_deg_mean).into(),
                p6b.as_ref().map(|c| c.half_angle_deg_mean).into(),
                p5v.as_ref().map(|c| c.basal_area_mean).into(),
                p5b.as_ref().map(|c| c.basal_area_mean).into(),
                p5b.as_ref().map(|c| c.apical_area_mean).into(),
                vm.converged.into(),
                r.converged.into(),
                start.label().into(),
                r.bvm.energy.into(),
                other.as_ref().map(|o| o.bvm.energy).into(),
                other
                    .as_ref()
                    .map(|o| f64::from(u8::from(o.converged)))
                    .into(),
                r.message.clone().into(),
            ]);
            let cell = r
                .bvm
                .cells
                .iter()
                .position(|c| c.neighbours == 5)
                .ok_or("no pentagon")?;
            // Short enough for a third of the figure's width.
            let title = format!(
                "{} Γ = {g}, {}: {}",
                rd.panel(),
                rd.words(),
                match (rd, start) {
                    (Reading::Hexagons, Start::Vm) => "section (from the VM)",
                    _ => "section through a pentagon",
                }
            );
            cuts.push((g, rd, r, cell, title));
        }
    }
    // One window for every section, so that the panels compare at one scale: half-width 2.6
    // of the tallest pentagon's heights.
    let h = cuts
        .iter()
        .map(|(_, _, r, cell, _)| r.bvm.cells[*cell].height)
        .fold(0.5, f64::max);
    for (g, rd, r, cell, title) in cuts {
        let p = section_pic(&r, cell, 2.6 * h, title)?;
        p.rows(g, rd, &mut sec_t);
        pics.push((rd, p));
    }
    let fig = Fig { t, pics, t1, level };
    finish(ctx, STEM, &[&fig.t, &sec_t], &fig)
}

struct Fig {
    t: Table,
    /// Each reading's sections, in Γ order.
    pics: Vec<(Reading, SectionPic)>,
    t1: u32,
    level: usize,
}

impl Fig {
    /// One row of three sections per three Γ, each reading on rows of its own.
    fn section_rows(&self) -> usize {
        READINGS
            .iter()
            .map(|&rd| self.pics.iter().filter(|p| p.0 == rd).count().div_ceil(3))
            .sum::<usize>()
            .max(1)
    }
}

/// A planar section through a pentagon in the plane's coordinates (u, w), units of V^{1/3}: u the
/// fixed in-plane direction, w the pentagon's axis (outward), the origin its basal centre.
struct SectionPic {
    title: String,
    note: String,
    /// The window to show (lower left, upper right); the panel widens one side to keep 1:1.
    lo: [f64; 2],
    hi: [f64; 2],
    /// Every cut cell near the window: cell, neighbour number, one closed loop.
    fills: Vec<(usize, usize, Vec<[f64; 2]>)>,
    /// The outlines by interface kind (each lateral segment is in both cells' loops, drawn twice).
    lines: Vec<(FaceKind, Vec<[f64; 2]>)>,
}

/// The section through `cell`'s axis, in a window of half-width `half` (shifted inward: the
/// shell curves away below).
fn section_pic(r: &RunResult, cell: usize, half: f64, title: String) -> R<SectionPic> {
    let mesh = rebuild_mesh(r)?;
    let (centre, axis) = cell_axis(r, Model::Bvm, cell)?;
    let (plane, u, w) = Plane::spanned(centre, shells::perpendicular(axis), axis)
        .ok_or("degenerate section plane")?;
    let mid = -0.35 * half;
    let (lo, hi) = ([-half, mid - half], [half, mid + half]);
    let s = section(&mesh, &plane);
    let nb = mesh.neighbours();
    let mut fills = Vec::new();
    let mut lines = Vec::new();
    let mut open = 0;
    // Keep what can reach the panel once it is widened to its aspect (at most twice the window).
    let near = |pts: &[[f64; 2]]| {
        pts.iter()
            .any(|p| p[0].abs() < 2.0 * half + 1e-9 && (p[1] - mid).abs() < 2.0 * half + 1e-9)
    };
    for b in &s.bodies {
        let BodyKind::Cell(c) = b.kind else {
            continue;
        };
        for l in b.loops.iter().chain(&b.open) {
            let q = l.project(&plane, u, w);
            if !near(&q) {
                continue;
            }
            // An open chain (a cell whose surface is not closed) is outlined, not filled.
            if l.closed {
                fills.push((c, nb.get(c).copied().unwrap_or(0), q));
            } else {
                open += 1;
            }
            for (kind, pts) in l.runs() {
                lines.push((kind, pts.iter().map(|&p| plane.to_2d(p, u, w)).collect()));
            }
        }
    }
    let note = format!(
        "BVM level {}, {} cells{}{}",
        r.spec.level,
        r.n_cells,
        if r.converged { "" } else { ", not converged" },
        if open > 0 {
            format!(", {open} open outlines (not filled)")
        } else {
            String::new()
        }
    );
    Ok(SectionPic {
        title,
        note,
        lo,
        hi,
        fills,
        lines,
    })
}

/// The sections table's columns: one row per loop point.
const SECTION_COLUMNS: &[&str] = &[
    "kappa_if_cells",
    "gamma",
    "cell",
    "neighbours",
    "loop",
    "point",
    "u",
    "w",
];

impl SectionPic {
    fn rows(&self, g: f64, rd: Reading, t: &mut Table) {
        for (k, (c, n, q)) in self.fills.iter().enumerate() {
            for (i, p) in q.iter().enumerate() {
                t.push(vec![
                    rd.label().into(),
                    g.into(),
                    (*c as f64).into(),
                    (*n as f64).into(),
                    (k as f64).into(),
                    (i as f64).into(),
                    p[0].into(),
                    p[1].into(),
                ]);
            }
        }
    }
}

/// A cell's fill: a light tint of its class colour (`shells::class_rgb`; hexagons, black in the
/// line plots, come out grey), so the black outlines stay visible.
fn fill(n: usize) -> RGBColor {
    let c = class_rgb(n);
    let f = if n == 6 { 0.3 } else { 0.55 };
    let m = |x: u8| (f * x as f64 + (1.0 - f) * 255.0).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

fn line_style(kind: FaceKind) -> (u32, bool) {
    // (width in pixels, dashed)
    match kind {
        FaceKind::Basal => (4, false),
        FaceKind::Apical => (3, true),
        FaceKind::Lateral => (1, false),
    }
}

fn draw_section<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &SectionPic) -> R<()>
where
    DB::ErrorType: 'static,
{
    let body = area.titled(&p.title, plot::font(22.0))?;
    let (_, h) = body.dim_in_pixel();
    let (chart_area, key) = body.split_vertically(h.saturating_sub(52));
    let build = |lo: [f64; 2], hi: [f64; 2]| {
        ChartBuilder::on(&chart_area)
            .margin(10)
            .x_label_area_size(48)
            .y_label_area_size(62)
            .build_cartesian_2d(lo[0]..hi[0], lo[1]..hi[1])
    };
    // Equal aspect: widen the window along the panel's longer side.
    let (px, py) = build(p.lo, p.hi)?.plotting_area().get_pixel_range();
    let (pw, ph) = ((px.end - px.start) as f64, (py.end - py.start) as f64);
    let (mut lo, mut hi) = (p.lo, p.hi);
    let (sx, sy) = ((hi[0] - lo[0]) / pw, (hi[1] - lo[1]) / ph);
    let (ax, s) = if sx > sy { (1, sx * ph) } else { (0, sy * pw) };
    let c = 0.5 * (lo[ax] + hi[ax]);
    lo[ax] = c - 0.5 * s;
    hi[ax] = c + 0.5 * s;
    let mut chart = build(lo, hi)?;
    debug_assert!({
        let (a, b) = (
            chart.backend_coord(&(lo[0], lo[1])),
            chart.backend_coord(&(hi[0], hi[1])),
        );
        let kx = (b.0 - a.0) as f64 / (hi[0] - lo[0]);
        let ky = (a.1 - b.1) as f64 / (hi[1] - lo[1]);
        (kx - ky).abs() < 0.01 * kx
    });
    chart
        .configure_mesh()
        .x_labels(7)
        .y_labels(7)
        .x_label_formatter(&|v| plot::tick(*v))
        .y_label_formatter(&|v| plot::tick(*v))
        .x_desc("in-plane distance (V^{1/3})")
        .y_desc("along the pentagon's axis (V^{1/3})")
        .label_style(plot::font(15.0))
        .axis_desc_style(plot::font(16.0))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(222, 222, 222))
        .draw()?;
    // Fills first, then the outlines: lateral, apical, basal on top.
    for (_, n, q) in &p.fills {
        let q = clip_polygon(q, lo, hi);
        if q.is_empty() {
            continue;
        }
        chart.draw_series(std::iter::once(Polygon::new(
            q.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
            fill(*n).filled(),
        )))?;
    }
    for want in [FaceKind::Lateral, FaceKind::Apical, FaceKind::Basal] {
        let (width, dashed) = line_style(want);
        let style = BLACK.stroke_width(width);
        for (kind, line) in &p.lines {
            if *kind != want {
                continue;
            }
            for piece in clip_polyline(line, lo, hi) {
                let pts: Vec<(f64, f64)> = piece.iter().map(|p| (p[0], p[1])).collect();
                if dashed {
                    chart.draw_series(std::iter::once(DashedPathElement::new(pts, 9, 6, style)))?;
                } else {
                    chart.draw_series(std::iter::once(PathElement::new(pts, style)))?;
                }
            }
        }
    }
    // Key: the interfaces on one row, the fills' classes and the note on the next.
    let mut x = 12;
    let y = 6;
    for (kind, lbl) in [
        (FaceKind::Basal, "basal (outer)"),
        (FaceKind::Apical, "apical (luminal)"),
        (FaceKind::Lateral, "lateral"),
    ] {
        let (width, dashed) = line_style(kind);
        let pts = vec![(x, y + 8), (x + 34, y + 8)];
        let style = BLACK.stroke_width(width);
        if dashed {
            key.draw(&DashedPathElement::new(pts, 9, 6, style))?;
        } else {
            key.draw(&PathElement::new(pts, style))?;
        }
        key.draw(&Text::new(lbl, (x + 40, y), plot::font(15.0)))?;
        x += 40 + 8 * lbl.chars().count() as i32 + 18;
    }
    let (mut x, y) = (12, y + 24);
    for (n, lbl) in [(5usize, "pentagon"), (6, "hexagon")] {
        key.draw(&Rectangle::new(
            [(x, y), (x + 16, y + 16)],
            fill(n).filled(),
        ))?;
        key.draw(&Rectangle::new(
            [(x, y), (x + 16, y + 16)],
            BLACK.stroke_width(1),
        ))?;
        key.draw(&Text::new(lbl, (x + 20, y), plot::font(15.0)))?;
        x += 20 + 8 * lbl.chars().count() as i32 + 14;
    }
    key.draw(&Text::new(p.note.clone(), (x + 6, y), plot::font(15.0)))?;
    Ok(())
}

impl Draw for Fig {
    fn size(&self) -> (u32, u32) {
        // Rows of three sections, above the line panels.
        (1800, 650 + 600 * self.section_rows() as u32)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> R<()>
    where
        DB::ErrorType: 'static,
    {
        let title = format!(
            "fig:energy_landscapes_extrusion (g–i, BVM) — ({},0) shell, κ_if = {KAPPA} on the hexagons (the paper's reading; g) or on every cell (g′), BVM level {}",
            self.t1, self.level
        );
        let body = root.titled(&title, plot::font(26.0))?;
        // The sections take `rows` shares of 600 px, the line panels one.
        let rows = self.section_rows() as u32;
        let (top, bottom) = body.split_vertically(body.dim_in_pixel().1 * rows / (rows + 1));
        let tops = top.split_evenly((rows as usize, 3));
        // Each reading starts a new row.
        let mut slot = 0;
        for rd in READINGS {
            let mine: Vec<&SectionPic> = self
                .pics
                .iter()
                .filter(|p| p.0 == rd)
                .map(|p| &p.1)
                .collect();
            for (k, p) in mine.iter().enumerate() {
                if let Some(a) = tops.get(slot + k) {
                    draw_section(a, p)?;
                }
            }
            slot += mine.len().div_ceil(3) * 3;
        }
        let bots = bottom.split_evenly((1, 3));
        // Per reading: the line, converged points filled, unconverged open.
        let series = |panel: &mut LinePanel, y: &str, vm: Option<&str>, who: &str, color| {
            for (rd, style, marker) in [
                (Reading::Hexagons, Style::Solid, 0u8),
                (Reading::All, Style::Dotted, 1u8),
            ] {
                let t = self.t.filter("kappa_if_cells", rd.label());
                let pts = t.xy("gamma", y);
                let conv = t.opt("bvm_converged");
                let (f, o): (Vec<_>, Vec<_>) =
                    pts.iter().zip(conv).partition(|(_, c)| *c == Some(1.0));
                panel.series.push(Series::new(
                    format!("{who}, BVM, {}", rd.words()),
                    pts.clone(),
                    color,
                    style,
                ));
                panel.series.push(Series::new(
                    "",
                    f.into_iter().map(|p| *p.0).collect(),
                    color,
                    Style::Markers(marker),
                ));
                if !o.is_empty() {
                    panel.series.push(Series::new(
                        "not converged",
                        o.into_iter().map(|p| *p.0).collect(),
                        color,
                        Style::Open,
                    ));
                }
            }
            if let Some(vm) = vm {
                // The VM start is the same for both readings.
                let t = self.t.filter("kappa_if_cells", Reading::Hexagons.label());
                panel.series.push(Series::new(
                    format!("{who}, VM"),
                    t.xy("gamma", vm),
                    color,
                    Style::Dashed,
                ));
            }
        };
        let mut h = LinePanel {
            title: "(h) opening angle".into(),
            x_label: "Γ = Γa = Γb (units of Γ_l)".into(),
            y_label: "δ/2 (°)".into(),
            headroom: 0.45,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        };
        series(
            &mut h,
            "pentagon_half_angle_deg_bvm",
            Some("pentagon_half_angle_deg_vm"),
            "pentagons",
            PENT,
        );
        series(
            &mut h,
            "hexagon_half_angle_deg_bvm",
            Some("hexagon_half_angle_deg_vm"),
            "hexagons",
            HEX,
        );
        plot::line_panel(&bots[0], &h)?;
        let mut i = LinePanel {
            title: "(i) pentagons' outer interface area".into(),
            x_label: "Γ = Γa = Γb (units of Γ_l)".into(),
            y_label: "A_outer (V^{2/3})".into(),
            headroom: 0.35,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        };
        series(
            &mut i,
            "pentagon_outer_area_bvm",
            Some("pentagon_outer_area_vm"),
            "pentagons",
            PENT,
        );
        plot::line_panel(&bots[1], &i)?;
        // Not a panel of the paper's: whether the luminal face is shut decides "partially extruded".
        let mut l = LinePanel {
            title: "(i′) pentagons' luminal interface area (0: shut)".into(),
            x_label: "Γ = Γa = Γb (units of Γ_l)".into(),
            y_label: "A_luminal (V^{2/3})".into(),
            headroom: 0.35,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        };
        series(&mut l, "pentagon_luminal_area_bvm", None, "pentagons", PENT);
        plot::line_panel(&bots[2], &l)
    }
}

#[cfg(test)]
mod tests {
    use super::lower_converged;

    #[test]
    fn the_lower_converged_start_is_drawn_and_an_unconverged_one_never_is() {
        let pick = |v: &[(bool, f64)]| lower_converged(v.iter().copied());
        assert_eq!(pick(&[(true, 490.52), (true, 490.40)]), 1);
        assert_eq!(pick(&[(true, 518.29), (true, 518.31)]), 0);
        // A lower energy that did not converge is not a minimum.
        assert_eq!(pick(&[(true, 490.52), (false, 480.0)]), 0);
        assert_eq!(pick(&[(false, 490.52), (true, 495.0)]), 1);
        // Nothing converged: the first start's run, drawn open.
        assert_eq!(pick(&[(false, 1.0), (false, 0.5)]), 0);
        assert_eq!(pick(&[(true, 465.69)]), 0);
    }
}
