//! Pictures of shells: an orthographic, flat-shaded painter's-algorithm renderer of triangle soups
//! to RGB images and PNG.
//!
//! A [`Soup`] is a list of triangles, each with a colour and a mask of which of its sides are
//! polygon edges (drawn as thin dark lines). [`Soup::from_shell`] triangulates every polygon of a
//! VM [`Shell`] around its corners' mean; [`Soup::from_bvm`] takes a [`BvmMesh`]'s facets, whose
//! polygon edges are the mesh's junctions. Cells are coloured by neighbour number
//! ([`class_color`]: pentagons red, hexagons light grey, heptagons blue, other classes distinct),
//! lateral faces a neutral tan, tinted next to pentagons and heptagons ([`lateral_color`]).
//! Junctions between two cells that are neighbours on that surface only (apical and basal
//! neighbours differ: a junction contracted on the other surface, or a `scutoid` split's new
//! junction) are drawn thicker, in [`ONE_SIDED_COLOR`].
//!
//! [`render`] projects orthographically along [`View::dir`], drops the triangles in front of an
//! optional cut plane (for cross sections), sorts the rest by depth and paints them far to near with
//! two-sided Lambert shading; each triangle's polygon edges are drawn right after it, so nearer
//! triangles hide them like the faces. Images are supersampled and box-filtered down.
//!
//! [`section`]: a true planar cross section of a BVM mesh, each body's cut as closed polygons
//! (for drawing as vector graphics), its segments labelled by interface kind.

use crate::bvm::BvmMesh;
use crate::bvm::mesh::FaceKind;
use crate::geom::{V3, cross, dot, sub, try_normalize};
use crate::shell::Shell;
use std::collections::HashSet;

pub mod section;

/// Colour of a cell with `n` neighbours: 5 red, 6 light grey, 7 blue, 4 green, 8 purple, 3 orange,
/// ≥ 9 brown.
pub fn class_color(n: usize) -> [u8; 3] {
    match n {
        5 => [214, 39, 40],
        6 => [215, 215, 215],
        7 => [31, 119, 180],
        4 => [44, 160, 44],
        8 => [148, 103, 189],
        0..=3 => [255, 127, 14],
        _ => [140, 86, 75],
    }
}

/// Colour of lateral faces (between two cells).
pub const LATERAL_COLOR: [u8; 3] = [222, 200, 160];

/// Colour of a lateral face between cells with `n0` and `n1` neighbours: a light tint of the
/// defect's class colour if either is a pentagon (first) or a heptagon, else [`LATERAL_COLOR`]
/// (so a cross section shows where the defects are).
pub fn lateral_color(n0: usize, n1: usize) -> [u8; 3] {
    let tint = |c: [u8; 3]| {
        [
            ((c[0] as u16 + 2 * 255) / 3) as u8,
            ((c[1] as u16 + 2 * 255) / 3) as u8,
            ((c[2] as u16 + 2 * 255) / 3) as u8,
        ]
    };
    if n0 == 5 || n1 == 5 {
        tint(class_color(5))
    } else if n0 == 7 || n1 == 7 {
        tint(class_color(7))
    } else {
        LATERAL_COLOR
    }
}

/// One triangle of a soup.
#[derive(Debug, Clone, PartialEq)]
pub struct Tri {
    pub p: [V3; 3],
    pub color: [u8; 3],
    /// `edges[i]`: side p[i] → p[(i + 1) % 3] is a polygon edge (drawn as a line).
    pub edges: [bool; 3],
    /// `one_sided[i]`: that edge is a junction between two cells that neighbour on this surface
    /// only (apical and basal neighbours differ there; drawn in [`ONE_SIDED_COLOR`]).
    pub one_sided: [bool; 3],
    /// The cell it belongs to (the first cell for lateral faces), if any.
    pub cell: Option<usize>,
}

/// Which interfaces of a shell go into a soup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Faces {
    pub apical: bool,
    pub basal: bool,
    pub lateral: bool,
}

impl Default for Faces {
    fn default() -> Self {
        Self {
            apical: true,
            basal: true,
            lateral: true,
        }
    }
}

/// A triangle soup.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Soup {
    pub tris: Vec<Tri>,
}

impl Soup {
    /// Every chosen polygon of a VM shell, fanned around its corners' mean; cells coloured by
    /// neighbour number unless `cell_colors` (one per cell) is given.
    pub fn from_shell(shell: &Shell, faces: Faces, cell_colors: Option<&[[u8; 3]]>) -> Soup {
        let nb = shell.neighbours();
        let col = |c: usize| {
            cell_colors
                .and_then(|v| v.get(c).copied())
                .unwrap_or(class_color(nb[c]))
        };
        let mut soup = Soup::default();
        for c in 0..shell.n_cells() {
            if faces.apical {
                soup.fan(shell, &shell.apical_face(c), col(c), Some(c));
            }
            if faces.basal {
                soup.fan(shell, &shell.basal_face(c), col(c), Some(c));
            }
        }
        if faces.lateral {
            for l in &shell.laterals {
                let q = shell.lateral_quad(l.corners[0], l.corners[1]);
                let color = lateral_color(nb[l.cells[0]], nb[l.cells[1]]);
                soup.fan(shell, &q, color, Some(l.cells[0]));
            }
        }
        soup
    }

    fn fan(&mut self, shell: &Shell, verts: &[usize], color: [u8; 3], cell: Option<usize>) {
        let k = verts.len();
        let mut m = [0.0; 3];
        for &v in verts {
            let p = shell.pos(v);
            for a in 0..3 {
                m[a] += p[a] / k as f64;
            }
        }
        for i in 0..k {
            self.tris.push(Tri {
                p: [m, shell.pos(verts[i]), shell.pos(verts[(i + 1) % k])],
                color,
                edges: [false, true, false],
                one_sided: [false; 3],
                cell,
            });
        }
    }

    /// The facets of a BVM mesh (chosen interfaces), polygon edges from its junctions; cells
    /// coloured by neighbour number unless `cell_colors` is given.
    pub fn from_bvm(mesh: &BvmMesh, faces: Faces, cell_colors: Option<&[[u8; 3]]>) -> Soup {
        let nb = mesh.neighbours();
        let junctions: HashSet<(usize, usize)> = mesh
            .junctions
            .iter()
            .map(|&([a, b], _)| (a.min(b), a.max(b)))
            .collect();
        let one_sided = one_sided_junctions(mesh);
        let mut soup = Soup::default();
        for f in &mesh.facets {
            let poly = &mesh.polygons[f.poly];
            let keep = match poly.kind {
                FaceKind::Apical => faces.apical,
                FaceKind::Basal => faces.basal,
                FaceKind::Lateral => faces.lateral,
            };
            if !keep {
                continue;
            }
            let cell = poly.cells[0];
            let class = |c: Option<usize>| c.and_then(|c| nb.get(c).copied()).unwrap_or(6);
            let color = match (poly.kind, cell) {
                (FaceKind::Lateral, _) => lateral_color(class(poly.cells[0]), class(poly.cells[1])),
                (_, Some(c)) => cell_colors
                    .and_then(|v| v.get(c).copied())
                    .unwrap_or(class_color(nb.get(c).copied().unwrap_or(0))),
                (_, None) => LATERAL_COLOR,
            };
            let key = |i: usize| {
                let (a, b) = (f.v[i], f.v[(i + 1) % 3]);
                (a.min(b), a.max(b))
            };
            let edges = std::array::from_fn(|i| junctions.contains(&key(i)));
            let one_sided = std::array::from_fn(|i| {
                poly.kind != FaceKind::Lateral && one_sided.contains(&key(i))
            });
            soup.tris.push(Tri {
                p: [mesh.pos(f.v[0]), mesh.pos(f.v[1]), mesh.pos(f.v[2])],
                color,
                edges,
                one_sided,
                cell,
            });
        }
        soup
    }

    /// Mean of all triangle corners (the shell's centre for a closed shell), or the origin.
    pub fn centroid(&self) -> V3 {
        let mut m = [0.0; 3];
        let n = 3 * self.tris.len();
        for t in &self.tris {
            for p in &t.p {
                for a in 0..3 {
                    m[a] += p[a] / n as f64;
                }
            }
        }
        m
    }
}

/// Colour of a junction between cells that neighbour on one surface only.
pub const ONE_SIDED_COLOR: [u8; 3] = [230, 0, 160];

/// The apical and basal junction edges (sorted vertex pairs) between two cells that are
/// neighbours on that surface only ([`crate::bvm::scutoid::one_sided_pairs`]).
pub fn one_sided_junctions(mesh: &BvmMesh) -> HashSet<(usize, usize)> {
    let pairs = crate::bvm::scutoid::one_sided_pairs(mesh);
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    // Each surface's edges, and the cell pair of the lateral face along each edge.
    let mut surface: [HashSet<(usize, usize)>; 2] = Default::default();
    let mut across = std::collections::HashMap::new();
    for f in &mesh.facets {
        let p = &mesh.polygons[f.poly];
        for r in 0..3 {
            let e = key(f.v[r], f.v[(r + 1) % 3]);
            match (p.kind, p.cells) {
                (FaceKind::Apical, _) => {
                    surface[0].insert(e);
                }
                (FaceKind::Basal, _) => {
                    surface[1].insert(e);
                }
                (FaceKind::Lateral, [Some(a), Some(b)]) => {
                    across.insert(e, key(a, b));
                }
                _ => {}
            }
        }
    }
    let mut out = HashSet::new();
    for (edges, pairs) in surface.iter().zip(&pairs) {
        out.extend(
            edges
                .iter()
                .filter(|e| across.get(e).is_some_and(|p| pairs.contains(p))),
        );
    }
    out
}

/// A cut plane: triangles whose centroid lies on the side `normal` (a unit vector) points to are
/// dropped, and so are those more than `thickness` behind the plane (`f64::INFINITY`: keep the
/// whole half-space; a finite value leaves a slab, a clean cross section).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    pub point: V3,
    pub normal: V3,
    pub thickness: f64,
}

/// How to look at a soup.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// Viewing direction (from the eye into the scene).
    pub dir: V3,
    /// Roughly up on the screen (made orthogonal to `dir`).
    pub up: V3,
    pub width: u32,
    pub height: u32,
    /// Direction the light comes from (towards the light); None: from the eye, up and left.
    pub light: Option<V3>,
    pub cut: Option<Cut>,
    pub background: [u8; 3],
    pub edge_color: [u8; 3],
    /// Edge line width in output pixels.
    pub edge_width: f64,
    /// Fraction of the image left free around the projected soup when fitting.
    pub margin: f64,
    /// Centre and half-width (world units) of the visible square region; None: fit the soup.
    pub frame: Option<(V3, f64)>,
    /// Supersampling factor (1 = none).
    pub supersample: u32,
    /// Drop triangles whose normal (right-handed in corner order) points away from the eye: for
    /// closed, outward-oriented surfaces seen from outside (smaller pictures, same look).
    pub cull_back: bool,
}

impl Default for View {
    fn default() -> Self {
        Self {
            dir: [0.0, 0.0, -1.0],
            up: [0.0, 1.0, 0.0],
            width: 400,
            height: 400,
            light: None,
            cut: None,
            background: [255, 255, 255],
            edge_color: [40, 40, 40],
            edge_width: 1.0,
            margin: 0.04,
            frame: None,
            supersample: 2,
            cull_back: false,
        }
    }
}

/// An RGB image, row-major from the top left.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Image {
    pub fn new(width: u32, height: u32, background: [u8; 3]) -> Self {
        let mut rgb = Vec::with_capacity((width * height * 3) as usize);
        for _ in 0..width * height {
            rgb.extend_from_slice(&background);
        }
        Self { width, height, rgb }
    }

    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * self.width + x) * 3) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let i = ((y as u32 * self.width + x as u32) * 3) as usize;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Box-filter down by an integer factor.
    fn downsample(&self, k: u32) -> Image {
        if k <= 1 {
            return self.clone();
        }
        let (w, h) = (self.width / k, self.height / k);
        let mut out = Image::new(w, h, [0, 0, 0]);
        for y in 0..h {
            for x in 0..w {
                let mut s = [0u32; 3];
                for dy in 0..k {
                    for dx in 0..k {
                        let p = self.pixel(x * k + dx, y * k + dy);
                        for c in 0..3 {
                            s[c] += p[c] as u32;
                        }
                    }
                }
                let n = k * k;
                let i = ((y * w + x) * 3) as usize;
                for c in 0..3 {
                    out.rgb[i + c] = ((s[c] + n / 2) / n) as u8;
                }
            }
        }
        out
    }

    /// PNG bytes (8-bit RGB).
    pub fn encode_png(&self) -> Result<Vec<u8>, String> {
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().map_err(|e| e.to_string())?;
            w.write_image_data(&self.rgb).map_err(|e| e.to_string())?;
            w.finish().map_err(|e| e.to_string())?;
        }
        Ok(bytes)
    }

    /// Write the PNG atomically ([`crate::geom::write_atomic`]).
    pub fn save_png(&self, path: &std::path::Path) -> Result<(), String> {
        let bytes = self.encode_png()?;
        crate::geom::write_atomic(path, bytes).map_err(|e| e.to_string())
    }
}

/// A triangle on the screen, in output pixels (x right, y down), shaded, in painting order.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenTri {
    pub p: [(f64, f64); 3],
    pub color: [u8; 3],
    pub edges: [bool; 3],
    pub one_sided: [bool; 3],
}

/// Project, cut, shade and depth-sort a soup: the triangles in painting order (far first), in
/// output pixel coordinates. [`render`] rasterises this list; a vector backend can draw it as is.
/// Errors on a degenerate view (zero or non-finite direction, `up` parallel to `dir`, zero size).
pub fn paint_list(soup: &Soup, view: &View) -> Result<Vec<ScreenTri>, String> {
    let f = try_normalize(view.dir).ok_or("render: view direction must be a non-zero vector")?;
    let r = try_normalize(cross(f, view.up)).ok_or("render: `up` must not be parallel to `dir`")?;
    let u = cross(r, f);
    if view.width == 0 || view.height == 0 {
        return Err("render: image size must be > 0".into());
    }
    let (w, h) = (view.width as f64, view.height as f64);
    let light = match view.light {
        Some(l) => try_normalize(l).ok_or("render: light direction must be non-zero")?,
        None => try_normalize([
            -f[0] + 0.45 * u[0] - 0.35 * r[0],
            -f[1] + 0.45 * u[1] - 0.35 * r[1],
            -f[2] + 0.45 * u[2] - 0.35 * r[2],
        ])
        .unwrap_or([-f[0], -f[1], -f[2]]),
    };
    // Keep the triangles behind the cut plane.
    let kept: Vec<&Tri> = soup
        .tris
        .iter()
        .filter(|t| t.p.iter().flatten().all(|v| v.is_finite()))
        .filter(|t| match &view.cut {
            None => true,
            Some(cut) => {
                let c = [
                    (t.p[0][0] + t.p[1][0] + t.p[2][0]) / 3.0,
                    (t.p[0][1] + t.p[1][1] + t.p[2][1]) / 3.0,
                    (t.p[0][2] + t.p[1][2] + t.p[2][2]) / 3.0,
                ];
                let d = dot(sub(c, cut.point), cut.normal);
                d <= 0.0 && d >= -cut.thickness
            }
        })
        .collect();
    if kept.is_empty() {
        return Ok(Vec::new());
    }
    // Screen coordinates (before scaling): (p·r, p·u); depth p·f.
    let (centre_x, centre_y, half) = match view.frame {
        Some((c, hw)) => {
            if !(hw.is_finite() && hw > 0.0) {
                return Err("render: frame half-width must be > 0".into());
            }
            (dot(c, r), dot(c, u), hw)
        }
        None => {
            let (mut x0, mut x1, mut y0, mut y1) = (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            );
            for t in &kept {
                for p in &t.p {
                    let (x, y) = (dot(*p, r), dot(*p, u));
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
            let aspect = w / h;
            let hw = (0.5 * (x1 - x0)).max(0.5 * (y1 - y0) * aspect).max(1e-12);
            (
                0.5 * (x0 + x1),
                0.5 * (y0 + y1),
                hw / (1.0 - 2.0 * view.margin).max(0.1),
            )
        }
    };
    let scale = 0.5 * w / half;
    let to_screen = |p: V3| -> (f64, f64) {
        (
            0.5 * w + scale * (dot(p, r) - centre_x),
            0.5 * h - scale * (dot(p, u) - centre_y),
        )
    };
    let mut order: Vec<(f64, usize)> = kept
        .iter()
        .enumerate()
        .map(|(i, t)| ((dot(t.p[0], f) + dot(t.p[1], f) + dot(t.p[2], f)) / 3.0, i))
        .collect();
    // Far first.
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut out = Vec::with_capacity(order.len());
    for &(_, i) in &order {
        let t = kept[i];
        let n = cross(sub(t.p[1], t.p[0]), sub(t.p[2], t.p[0]));
        let shade = match try_normalize(n) {
            Some(n) if view.cull_back && dot(n, f) > 0.0 => continue,
            Some(n) => 0.35 + 0.65 * dot(n, light).abs(),
            None => continue,
        };
        let c = [
            (t.color[0] as f64 * shade).round().min(255.0) as u8,
            (t.color[1] as f64 * shade).round().min(255.0) as u8,
            (t.color[2] as f64 * shade).round().min(255.0) as u8,
        ];
        out.push(ScreenTri {
            p: [to_screen(t.p[0]), to_screen(t.p[1]), to_screen(t.p[2])],
            color: c,
            edges: t.edges,
            one_sided: t.one_sided,
        });
    }
    Ok(out)
}

/// Render a soup to an image (see [`paint_list`] for the errors).
pub fn render(soup: &Soup, view: &View) -> Result<Image, String> {
    let list = paint_list(soup, view)?;
    let ss = view.supersample.clamp(1, 8);
    let mut img = Image::new(view.width * ss, view.height * ss, view.background);
    let k = ss as f64;
    let lw = (view.edge_width * k).max(1.0);
    for t in &list {
        let s = t.p.map(|(x, y)| (x * k, y * k));
        fill_triangle(&mut img, s, t.color);
        for e in 0..3 {
            if t.one_sided[e] {
                draw_line(&mut img, s[e], s[(e + 1) % 3], 2.5 * lw, ONE_SIDED_COLOR);
            } else if t.edges[e] {
                draw_line(&mut img, s[e], s[(e + 1) % 3], lw, view.edge_color);
            }
        }
    }
    Ok(img.downsample(ss))
}

/// Fill a screen triangle (pixel centres inside, top-left inclusive enough for a soup).
fn fill_triangle(img: &mut Image, s: [(f64, f64); 3], c: [u8; 3]) {
    let x0 = s
        .iter()
        .map(|p| p.0)
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0) as i64;
    let x1 = s
        .iter()
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil()
        .min(img.width as f64 - 1.0) as i64;
    let y0 = s
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0) as i64;
    let y1 = s
        .iter()
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil()
        .min(img.height as f64 - 1.0) as i64;
    let area = (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[2].0 - s[0].0) * (s[1].1 - s[0].1);
    if area.abs() < 1e-12 {
        return;
    }
    let edge = |a: (f64, f64), b: (f64, f64), p: (f64, f64)| {
        (b.0 - a.0) * (p.1 - a.1) - (p.0 - a.0) * (b.1 - a.1)
    };
    // A small tolerance closes the hairline gaps between neighbouring triangles.
    let eps = -1e-9 * area.abs() - 0.5 * area.abs().sqrt() * 1e-3;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let p = (x as f64 + 0.5, y as f64 + 0.5);
            let (w0, w1, w2) = (
                edge(s[1], s[2], p) * area.signum(),
                edge(s[2], s[0], p) * area.signum(),
                edge(s[0], s[1], p) * area.signum(),
            );
            if w0 >= eps && w1 >= eps && w2 >= eps {
                img.put(x, y, c);
            }
        }
    }
}

/// A line of width `lw` pixels: discs stamped along the segment.
fn draw_line(img: &mut Image, a: (f64, f64), b: (f64, f64), lw: f64, c: [u8; 3]) {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    let steps = (len * 2.0).ceil().max(1.0) as usize;
    let rad = 0.5 * lw;
    let ir = rad.ceil() as i64;
    for k in 0..=steps {
        let t = k as f64 / steps as f64;
        let (px, py) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        let (cx, cy) = (px.floor() as i64, py.floor() as i64);
        for dy in -ir..=ir {
            for dx in -ir..=ir {
                let (x, y) = (cx + dx, cy + dy);
                let (qx, qy) = (x as f64 + 0.5 - px, y as f64 + 0.5 - py);
                if qx * qx + qy * qy <= rad * rad + 0.25 {
                    img.put(x, y, c);
                }
            }
        }
    }
}
