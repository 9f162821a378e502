//! Shared pieces of the shell figures: the BVM runs (`bubbly::pipeline`, cached under
//! `<data-dir>/bvm_runs/`, or read from a sweep's results folder with `--results`), the tables
//! every shell figure writes (per-class summaries and per-cell rows), shell pictures
//! (`bubbly::render`) placed into plotters panels, and sweep panels.
//!
//! Each shell figure lists its runs before running any (`runs(ctx)`, from the same list its
//! drawing code runs), so `fig --plan` can write them as a sweep plan; no figure's spec depends
//! on another run's result.

use crate::Ctx;
use crate::out::{R, Table};
use crate::plot::{self, Band, LinePanel, RefLine, Series, Style};
use bubbly::bvm::mesh::FaceKind;
use bubbly::pipeline::{Method, RunResult, RunSpec, ShellSpec, Side, rebuild, run_cached};
use bubbly::render::{Cut, Faces, Image, ScreenTri, Soup, View, class_color, paint_list, render};
use bubbly::sweep::{self, Status, Stored};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub const PENT: RGBColor = RGBColor(214, 39, 40);
pub const HEX: RGBColor = RGBColor(0, 0, 0);
pub const HEPT: RGBColor = RGBColor(31, 119, 180);

pub fn class_rgb(n: usize) -> RGBColor {
    match n {
        5 => PENT,
        6 => HEX,
        7 => HEPT,
        _ => {
            let c = class_color(n);
            RGBColor(c[0], c[1], c[2])
        }
    }
}

pub fn cache_dir(ctx: &Ctx) -> PathBuf {
    ctx.data_dir.join("bvm_runs")
}

/// A figure's shell runs, each with the name its progress line gives it.
pub type Runs = Vec<(String, RunSpec)>;

/// Why a run is not in a `--results` folder (without reading its record), or None when it is.
pub fn absent(dir: &Path, spec: &RunSpec) -> Option<String> {
    match sweep::status_of(dir, &spec.key()) {
        Status::Done => None,
        Status::Missing => Some("is missing".into()),
        Status::Failed => Some(match sweep::stored(dir, spec) {
            Ok(Stored::Failed(m)) => format!("failed ({m})"),
            _ => "failed".into(),
        }),
    }
}

/// How to fill a `--results` folder: how the missing-run errors end.
pub fn how_to_compute(ctx: &Ctx, dir: &Path) -> String {
    format!(
        "compute the missing runs with `fig{} --plan PLAN FIGURE...` then `bubbly sweep run PLAN \
         --results {}`",
        if ctx.quick { " --quick" } else { "" },
        dir.display()
    )
}

/// A run as the cache and the errors name it: label and key.
pub fn run_name(spec: &RunSpec) -> String {
    format!("{}-{}", spec.label(), spec.key())
}

/// The run of `spec`: with `--results DIR` read from the sweep's results folder, else from the
/// cache or computed (and cached), with one progress line on stderr.
pub fn get(ctx: &Ctx, what: &str, spec: &RunSpec) -> R<RunResult> {
    if let Some(dir) = &ctx.results {
        let why = match sweep::stored(dir, spec).map_err(|e| format!("{what}: {e}"))? {
            Stored::Done(r) => return Ok(*r),
            Stored::Failed(m) => format!("failed ({m})"),
            Stored::Missing => "is missing".into(),
        };
        return Err(format!(
            "{what}: run {} {why} in {}; {}",
            run_name(spec),
            dir.display(),
            how_to_compute(ctx, dir)
        )
        .into());
    }
    let t = Instant::now();
    let (r, cached) = run_cached(spec, &cache_dir(ctx)).map_err(|e| format!("{what}: {e}"))?;
    if !cached {
        eprintln!(
            "fig: {what}: {} cells, level {}, {:.1} s, converged = {} ({})",
            r.n_cells,
            spec.level,
            t.elapsed().as_secs_f64(),
            r.converged,
            r.message
        );
    }
    Ok(r)
}

/// The reference shell of the random-shell figures: `fig:fig_shells_pentagonal_collapse`'s
/// 400-cell random shell at Γ_a = Γ_b = 0.9 (62 cells with --quick), level 0.
pub fn random_ref(ctx: &Ctx) -> RunSpec {
    let mut s = RunSpec::new(
        ShellSpec::Random {
            n: if ctx.quick { 62 } else { 400 },
            seed: 1,
        },
        0.9,
        0,
    );
    limits(ctx, &mut s);
    s
}

/// Iteration limits of the figure runs, collapse handling, and the BVM minimiser: L-BFGS then
/// Newton (`Method::Auto`), named so the runs do not follow changes of the library's default.
/// The iteration limit (shared by a level's topology rounds) decides every result, so every
/// machine draws the same numbers; the wall-clock limit is a safety net far above what the runs
/// take here (a run stopped by it is reported unconverged, with "time limit" in its message).
pub fn limits(ctx: &Ctx, s: &mut RunSpec) {
    s.method = Method::Auto;
    s.tol = 1e-4;
    s.max_iter = if ctx.quick { 300 } else { 20_000 };
    s.max_seconds = Some(if ctx.quick { 120.0 } else { 1800.0 });
    // Vanishing edges and faces are contracted (the paper's shells lose luminal faces).
    s.collapses = true;
}

/// Projected Newton from the start (bending, where L-BFGS diverges) with its own iteration limit:
/// one Newton step of a bending shell costs a sparse KKT factorisation (~2.5 s for the (12,0)
/// shell at level 0 here), thousands of L-BFGS steps' worth.
pub fn newton(s: &mut RunSpec) {
    s.method = Method::Newton;
    s.max_iter = 40;
}

pub const SUMMARY_COLUMNS: [&str; 19] = [
    "panel",
    "x",
    "model",
    "neighbours",
    "count",
    "half_angle_deg_mean",
    "half_angle_deg_q05",
    "half_angle_deg_q95",
    "apical_area_mean",
    "basal_area_mean",
    "area_ratio_mean",
    "asphericity",
    "mean_radius",
    "converged",
    "n_cells",
    "level",
    "seed",
    "run",
    "message",
];

pub const CELL_COLUMNS: [&str; 11] = [
    "panel",
    "x",
    "model",
    "run",
    "cell",
    "neighbours",
    "half_angle_deg",
    "apical_area",
    "basal_area",
    "converged",
    "level",
];

fn seed_of(spec: &RunSpec) -> f64 {
    match spec.shell {
        ShellSpec::Random { seed, .. } => seed as f64,
        ShellSpec::CasparKlug { .. } | ShellSpec::File { .. } => 0.0,
    }
}

/// A run's two sides as rows of a summary table (one row per class and model) and, if given, of a
/// per-cell table.
pub fn add_run(summary: &mut Table, cells: Option<&mut Table>, panel: &str, x: f64, r: &RunResult) {
    let run = run_name(&r.spec);
    // A run without a VM start (a file's cell complex) has the BVM row only.
    let vm = r.vm.as_ref().map(|vm| ("VM", vm, vm.converged, 0.0));
    let bvm = ("BVM", &r.bvm, r.converged, r.spec.level as f64);
    let sides: Vec<(&str, &Side, bool, f64)> = vm.into_iter().chain([bvm]).collect();
    for &(model, side, conv, level) in &sides {
        for c in side.classes() {
            summary.push(vec![
                panel.into(),
                x.into(),
                model.into(),
                (c.neighbours as f64).into(),
                (c.count as f64).into(),
                c.half_angle_deg_mean.into(),
                c.half_angle_deg_q05.into(),
                c.half_angle_deg_q95.into(),
                c.apical_area_mean.into(),
                c.basal_area_mean.into(),
                c.area_ratio_mean.into(),
                side.asphericity.into(),
                side.mean_radius.into(),
                conv.into(),
                (r.n_cells as f64).into(),
                level.into(),
                seed_of(&r.spec).into(),
                run.clone().into(),
                side.message.clone().into(),
            ]);
        }
    }
    if let Some(t) = cells {
        for &(model, side, conv, level) in &sides {
            for (i, c) in side.cells.iter().enumerate() {
                t.push(vec![
                    panel.into(),
                    x.into(),
                    model.into(),
                    run.clone().into(),
                    (i as f64).into(),
                    (c.neighbours as f64).into(),
                    c.half_angle_deg.into(),
                    c.apical_area.into(),
                    c.basal_area.into(),
                    conv.into(),
                    level.into(),
                ]);
            }
        }
    }
}

/// Rows of `t` whose numeric column `col` equals `v`.
pub fn filter_num(t: &Table, col: &str, v: f64) -> Table {
    let vals = t.opt(col);
    Table {
        file: t.file.clone(),
        columns: t.columns.clone(),
        rows: t
            .rows
            .iter()
            .zip(vals)
            .filter(|(_, x)| *x == Some(v))
            .map(|(r, _)| r.clone())
            .collect(),
    }
}

/// Both filters: string `panel`, `model`, and the class `neighbours`.
pub fn select(t: &Table, panel: &str, model: &str, n: usize) -> Table {
    filter_num(
        &t.filter("panel", panel).filter("model", model),
        "neighbours",
        n as f64,
    )
}

/// A sweep panel: per class (5, 6, 7) the BVM mean (filled: converged, open: not) with its 5–95 %
/// band, thin red lines for the individual pentagons (from `cells`, when they keep their identity
/// across the sweep), a dotted reference line.
#[allow(clippy::too_many_arguments)]
pub fn sweep_panel(
    summary: &Table,
    cells: Option<&Table>,
    panel: &str,
    title: &str,
    x_label: &str,
    reference: Option<f64>,
    log_x: bool,
    legend: bool,
) -> LinePanel {
    let mut p = LinePanel {
        title: title.into(),
        x_label: x_label.into(),
        y_label: "opening angle δ/2 (°)".into(),
        log_x,
        headroom: 0.25,
        ..Default::default()
    };
    if let Some(cells) = cells {
        let c = filter_num(
            &cells.filter("panel", panel).filter("model", "BVM"),
            "neighbours",
            5.0,
        );
        let ids = c.f("cell");
        let mut distinct: Vec<f64> = ids.clone();
        distinct.sort_by(f64::total_cmp);
        distinct.dedup();
        for id in distinct {
            let mut pts = filter_num(&c, "cell", id).xy("x", "half_angle_deg");
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            if pts.len() > 1 {
                p.series
                    .push(Series::new("", pts, RGBColor(240, 150, 150), Style::Thin));
            }
        }
    }
    for (n, name) in [(5usize, "pentagons"), (6, "hexagons"), (7, "heptagons")] {
        let t = select(summary, panel, "BVM", n);
        if t.rows.is_empty() {
            continue;
        }
        let xs = t.opt("x");
        let lo = t.opt("half_angle_deg_q05");
        let hi = t.opt("half_angle_deg_q95");
        let mut band: Vec<(f64, f64, f64)> = xs
            .iter()
            .zip(lo.iter().zip(&hi))
            .filter_map(|(x, (l, h))| Some(((*x)?, (*l)?, (*h)?)))
            .collect();
        band.sort_by(|a, b| a.0.total_cmp(&b.0));
        p.bands.push(Band {
            label: String::new(),
            points: band,
            color: class_rgb(n),
        });
        let conv = t.opt("converged");
        let mean = t.opt("half_angle_deg_mean");
        let (mut filled, mut open) = (Vec::new(), Vec::new());
        for ((x, m), c) in xs.iter().zip(&mean).zip(&conv) {
            if let (Some(x), Some(m)) = (x, m) {
                if *c == Some(1.0) {
                    filled.push((*x, *m));
                } else {
                    open.push((*x, *m));
                }
            }
        }
        let mut all: Vec<(f64, f64)> = filled.iter().chain(&open).copied().collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        p.series
            .push(Series::new("", all, class_rgb(n), Style::Solid));
        p.series.push(Series::new(
            if legend {
                format!("{name}: mean, 5–95 % band")
            } else {
                String::new()
            },
            filled,
            class_rgb(n),
            Style::Markers(0),
        ));
        p.series
            .push(Series::new("", open, class_rgb(n), Style::Open));
    }
    if legend {
        p.series.push(Series::new(
            "open: not converged",
            vec![],
            RGBColor(90, 90, 90),
            Style::Open,
        ));
        if cells.is_some() {
            p.series.push(Series::new(
                "single pentagons",
                vec![],
                RGBColor(240, 150, 150),
                Style::Thin,
            ));
        }
    }
    if let Some(r) = reference {
        p.ref_lines.push(RefLine {
            vertical: true,
            at: r,
            label: if legend {
                "reference".into()
            } else {
                String::new()
            },
            color: RGBColor(90, 90, 90),
        });
    }
    p
}

/// Which model of a run to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Model {
    Vm,
    Bvm,
}

/// A rendered shell: the raster image (for PNG) and the painted triangles (for SVG).
pub struct Pic {
    pub title: String,
    pub img: Image,
    pub list: Vec<ScreenTri>,
    pub note: String,
}

/// An oblique view of a whole shell from outside (back faces culled: use with [`OUTSIDE`]).
pub fn oblique(size: u32) -> View {
    View {
        dir: [-0.55, -0.75, -0.4],
        up: [0.0, 0.0, 1.0],
        width: size,
        height: size,
        cull_back: true,
        ..Default::default()
    }
}

/// The faces seen from outside a closed shell: the basal (outer) ones.
pub const OUTSIDE: Faces = Faces {
    apical: false,
    basal: true,
    lateral: false,
};

/// Centre of a cell (mean of its basal corners) and the unit radial direction of a cell in a VM
/// shell rebuilt from `r`.
pub fn cell_axis(r: &RunResult, model: Model, cell: usize) -> R<([f64; 3], [f64; 3])> {
    let (shell, mesh) = rebuild(r)?;
    let pts: Vec<[f64; 3]> = match model {
        Model::Vm => shell.cells[cell]
            .iter()
            .map(|&j| shell.pos(shell.basal(j)))
            .collect(),
        // The BVM's own basal polygon: after collapses the mesh's vertex numbering is its own.
        Model::Bvm => mesh
            .polygons
            .iter()
            .find(|p| p.kind == FaceKind::Basal && p.cells[0] == Some(cell))
            .ok_or_else(|| format!("cell {cell} has no basal polygon"))?
            .corners
            .iter()
            .map(|&v| mesh.pos(v))
            .collect(),
    };
    let mut c = [0.0; 3];
    for p in &pts {
        for a in 0..3 {
            c[a] += p[a] / pts.len() as f64;
        }
    }
    let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt().max(1e-300);
    Ok((c, [c[0] / n, c[1] / n, c[2] / n]))
}

/// Render one side of a run.
pub fn pic(
    r: &RunResult,
    model: Model,
    view: &View,
    faces: Faces,
    title: impl Into<String>,
) -> R<Pic> {
    let (shell, mesh) = rebuild(r)?;
    let soup = match model {
        Model::Vm => Soup::from_shell(&shell, faces, None),
        Model::Bvm => Soup::from_bvm(&mesh, faces, None),
    };
    let img = render(&soup, view)?;
    let mut v = view.clone();
    v.supersample = 1;
    let list = paint_list(&soup, &v)?;
    let conv = match model {
        Model::Vm => r.vm_side()?.converged,
        Model::Bvm => r.converged,
    };
    let note = match model {
        Model::Vm => format!(
            "VM, {} cells{}",
            r.n_cells,
            if conv { "" } else { ", not converged" }
        ),
        Model::Bvm => format!(
            "BVM level {}, {} cells, {} one-sided neighbour pairs (magenta){}",
            r.spec.level,
            r.n_cells,
            bubbly::bvm::scutoid::one_sided_pairs(&mesh)
                .iter()
                .map(|s| s.len())
                .sum::<usize>(),
            if conv { "" } else { ", not converged" }
        ),
    };
    Ok(Pic {
        title: title.into(),
        img,
        list,
        note,
    })
}

/// The unit direction perpendicular to a (unit) cell axis that the section views and cuts use:
/// x made orthogonal to the axis, or y where the axis is near x.
pub fn perpendicular(axis: [f64; 3]) -> [f64; 3] {
    let t = if axis[0].abs() < 0.8 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let d = axis[0] * t[0] + axis[1] * t[1] + axis[2] * t[2];
    let perp = [t[0] - d * axis[0], t[1] - d * axis[1], t[2] - d * axis[2]];
    let n = (perp[0].powi(2) + perp[1].powi(2) + perp[2].powi(2)).sqrt();
    [perp[0] / n, perp[1] / n, perp[2] / n]
}

/// A cross section through a cell: a slab `thickness` thick behind the plane through the shell
/// centre that contains the cell's radial axis, seen perpendicular to it, framed around the cell.
pub fn section_view(
    axis: [f64; 3],
    centre: [f64; 3],
    half_width: f64,
    thickness: f64,
    size: u32,
) -> View {
    let perp = perpendicular(axis);
    View {
        dir: perp,
        up: axis,
        width: size,
        height: size,
        cut: Some(Cut {
            point: centre,
            normal: [-perp[0], -perp[1], -perp[2]],
            thickness,
        }),
        // The shell curves away below the cell: frame a little inward of it.
        frame: Some((
            [
                centre[0] - 0.35 * half_width * axis[0],
                centre[1] - 0.35 * half_width * axis[1],
                centre[2] - 0.35 * half_width * axis[2],
            ],
            half_width,
        )),
        edge_width: 1.2,
        ..Default::default()
    }
}

/// A view from outside along a cell's axis, framed around it.
#[allow(dead_code)]
pub fn top_view(axis: [f64; 3], centre: [f64; 3], half_width: f64, size: u32) -> View {
    let up = if axis[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    View {
        dir: [-axis[0], -axis[1], -axis[2]],
        up,
        width: size,
        height: size,
        frame: Some((centre, half_width)),
        ..Default::default()
    }
}

/// Draw a picture into a panel: title on top, the image centred, a colour key and note below.
pub fn draw_pic<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Pic) -> R<()>
where
    DB::ErrorType: 'static,
{
    let body = area.titled(&p.title, plot::font(22.0))?;
    let (w, h) = body.dim_in_pixel();
    let (iw, ih) = (p.img.width as i32, p.img.height as i32);
    let x0 = ((w as i32 - iw) / 2).max(0);
    let y0 = ((h as i32 - 40 - ih) / 2).max(0);
    if std::any::type_name::<DB>().contains("SVG") {
        for t in &p.list {
            let pts: Vec<(i32, i32)> =
                t.p.iter()
                    .map(|&(x, y)| (x0 + x.round() as i32, y0 + y.round() as i32))
                    .collect();
            let c = RGBColor(t.color[0], t.color[1], t.color[2]);
            body.draw(&Polygon::new(pts.clone(), c.filled()))?;
            for e in 0..3 {
                let [r, g, b] = bubbly::render::ONE_SIDED_COLOR;
                let style = if t.one_sided[e] {
                    RGBColor(r, g, b).stroke_width(3)
                } else if t.edges[e] {
                    RGBColor(40, 40, 40).stroke_width(1)
                } else {
                    continue;
                };
                body.draw(&PathElement::new(vec![pts[e], pts[(e + 1) % 3]], style))?;
            }
        }
    } else if let Some(el) =
        BitMapElement::with_owned_buffer((x0, y0), (p.img.width, p.img.height), p.img.rgb.clone())
    {
        body.draw(&el)?;
    }
    // Colour key and note (only the note in a narrow panel).
    if w < 600 {
        // A narrow panel (an inset) wraps its note at words: one line would run off its edge.
        let lines = wrap_words(&p.note, chars_in(w as i32 - 12, 14.0).max(12));
        let ky = (y0 + ih + 8).min(h as i32 - 18 * lines.len() as i32 - 4);
        return draw_lines(&body, &lines, (6, ky), 14.0);
    }
    let ky = (y0 + ih + 8).min(h as i32 - 30);
    let mut x = 10;
    for (n, lbl) in [(4usize, "4"), (5, "5"), (6, "6"), (7, "7"), (8, "8")] {
        let c = class_color(n);
        body.draw(&Rectangle::new(
            [(x, ky), (x + 16, ky + 16)],
            RGBColor(c[0], c[1], c[2]).filled(),
        ))?;
        body.draw(&Rectangle::new(
            [(x, ky), (x + 16, ky + 16)],
            RGBColor(60, 60, 60).stroke_width(1),
        ))?;
        body.draw(&Text::new(lbl, (x + 20, ky), plot::font(16.0)))?;
        x += 42;
    }
    // The note after the key, wrapped at words to the panel's width.
    let text = "neighbours;  ".to_string() + &p.note;
    let lines = wrap_words(&text, chars_in(w as i32 - x - 8, 16.0).max(12));
    draw_lines(&body, &lines, (x + 4, ky), 16.0)
}

/// About how many characters of the figures' font at `size` fit in `px` pixels (half an em each).
fn chars_in(px: i32, size: f64) -> usize {
    (px.max(0) as f64 / (0.5 * size)) as usize
}

/// Lines of text one under the other, 18 px apart, from `at` down.
fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[String],
    at: (i32, i32),
    size: f64,
) -> R<()>
where
    DB::ErrorType: 'static,
{
    for (i, line) in lines.iter().enumerate() {
        area.draw(&Text::new(
            line.as_str(),
            (at.0, at.1 + 18 * i as i32),
            plot::font(size),
        ))?;
    }
    Ok(())
}

/// `text` broken at spaces into lines of at most `width` characters (a longer word keeps its line).
fn wrap_words(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(l) if l.len() + 1 + word.len() <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// A sweep panel's runs: each x (repeated for several shells at one x) with its spec, and whether
/// the panel writes per-cell rows.
pub struct Panel {
    pub panel: &'static str,
    pub runs: Vec<(f64, RunSpec)>,
    pub cells: bool,
}

impl Panel {
    /// `make(x)` for every x.
    pub fn new(
        panel: &'static str,
        xs: &[f64],
        make: impl Fn(f64) -> RunSpec,
        cells: bool,
    ) -> Self {
        Self {
            panel,
            runs: xs.iter().map(|&x| (x, make(x))).collect(),
            cells,
        }
    }

    /// The reference random shell ([`random_ref`]) with `set(spec, x)` applied at every x.
    pub fn of_reference(
        ctx: &Ctx,
        panel: &'static str,
        xs: &[f64],
        set: fn(&mut RunSpec, f64),
        cells: bool,
    ) -> Self {
        let base = random_ref(ctx);
        Self::new(
            panel,
            xs,
            |x| {
                let mut s = base.clone();
                set(&mut s, x);
                s
            },
            cells,
        )
    }

    pub fn xs(&self) -> Vec<f64> {
        self.runs.iter().map(|r| r.0).collect()
    }

    fn name(&self, what: &str, x: f64) -> String {
        format!("{what} ({}, x = {x})", self.panel)
    }
}

/// The runs of some panels, named as [`sweep`] names them.
pub fn panel_runs(what: &str, panels: &[Panel]) -> Runs {
    panels
        .iter()
        .flat_map(|p| p.runs.iter().map(|(x, s)| (p.name(what, *x), s.clone())))
        .collect()
}

/// Run every run of a panel (cached), adding each to the summary (and, if the panel says so, the
/// per-cell) table under the panel's name.
pub fn sweep(
    ctx: &Ctx,
    what: &str,
    p: &Panel,
    summary: &mut Table,
    cells: &mut Table,
) -> R<Vec<RunResult>> {
    let mut out = Vec::new();
    for (x, spec) in &p.runs {
        let r = get(ctx, &p.name(what, *x), spec)?;
        add_run(summary, p.cells.then_some(&mut *cells), p.panel, *x, &r);
        out.push(r);
    }
    Ok(out)
}

/// Drop a value equal to the reference to None (so the reference run is shared through the cache).
pub fn unless_ref(v: f64, reference: f64) -> Option<f64> {
    ((v - reference).abs() > 1e-12).then_some(v)
}

#[cfg(test)]
mod tests {
    use super::wrap_words;

    #[test]
    fn a_note_wraps_at_words_within_its_width() {
        let note = "BVM level 1, 42 cells, 60 one-sided neighbour pairs (magenta)";
        let lines = wrap_words(note, 24);
        assert_eq!(
            lines,
            [
                "BVM level 1, 42 cells,",
                "60 one-sided neighbour",
                "pairs (magenta)"
            ]
        );
        assert!(lines.iter().all(|l| l.len() <= 24));
        assert_eq!(lines.join(" "), note);
        // A word longer than the width keeps a line of its own.
        assert_eq!(
            wrap_words("a verylongword b", 4),
            ["a", "verylongword", "b"]
        );
    }
}
