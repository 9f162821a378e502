//! The shell renderer (`bubbly::render`): deterministic pictures of known shapes, checked pixel by
//! pixel where the colour is known, and decoded back from PNG.

use bubbly::render::{Cut, Faces, Image, Soup, Tri, View, class_color, render};
use bubbly::shell::caspar_klug;

fn square(z: f64, half: f64, color: [u8; 3]) -> Vec<Tri> {
    let p = |x: f64, y: f64| [x, y, z];
    vec![
        Tri {
            p: [p(-half, -half), p(half, -half), p(half, half)],
            color,
            edges: [true, true, false],
            one_sided: [false; 3],
            cell: None,
        },
        Tri {
            p: [p(-half, -half), p(half, half), p(-half, half)],
            color,
            edges: [false, true, true],
            one_sided: [false; 3],
            cell: None,
        },
    ]
}

fn view() -> View {
    View {
        width: 100,
        height: 100,
        frame: Some(([0.0, 0.0, 0.0], 1.0)),
        light: Some([0.0, 0.0, 1.0]),
        supersample: 1,
        ..Default::default()
    }
}

fn is_reddish(c: [u8; 3]) -> bool {
    c[0] > 150 && c[1] < 80 && c[2] < 80
}
fn is_bluish(c: [u8; 3]) -> bool {
    c[2] > 150 && c[0] < 80
}

#[test]
fn a_square_facing_the_light_keeps_its_colour_with_dark_edges() {
    let soup = Soup {
        tris: square(0.0, 0.5, [200, 20, 20]),
    };
    let img = render(&soup, &view()).unwrap();
    assert_eq!((img.width, img.height), (100, 100));
    // Facing the light: full Lambert shade, the colour itself.
    assert_eq!(img.pixel(50, 50), [200, 20, 20]);
    // Outside the square (it spans pixels 25..75): background.
    assert_eq!(img.pixel(5, 5), [255, 255, 255]);
    assert_eq!(img.pixel(90, 50), [255, 255, 255]);
    // On its boundary (x = 0.5 → pixel 75): the dark edge colour.
    let e = img.pixel(74, 50);
    assert!(e[0] < 90 && e[1] < 90 && e[2] < 90, "edge pixel {e:?}");
    // The diagonal between the two triangles is not a polygon edge: no line there.
    assert_eq!(img.pixel(40, 60), [200, 20, 20]);
}

#[test]
fn nearer_triangles_cover_farther_ones_whatever_the_order() {
    // View along −z: larger z is nearer to the eye.
    let red = square(1.0, 0.3, [220, 30, 30]);
    let blue = square(-1.0, 0.6, [30, 30, 220]);
    for tris in [
        [red.clone(), blue.clone()].concat(),
        [blue.clone(), red.clone()].concat(),
    ] {
        let img = render(&Soup { tris }, &view()).unwrap();
        assert!(is_reddish(img.pixel(50, 50)), "{:?}", img.pixel(50, 50));
        // Outside the small red square but inside the blue one.
        assert!(is_bluish(img.pixel(50, 25)), "{:?}", img.pixel(50, 25));
    }
    // A cut plane through z = 0 with its normal toward the eye drops the red square.
    let mut v = view();
    v.cut = Some(Cut {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
        thickness: f64::INFINITY,
    });
    let img = render(
        &Soup {
            tris: [red, blue].concat(),
        },
        &v,
    )
    .unwrap();
    assert!(is_bluish(img.pixel(50, 50)), "{:?}", img.pixel(50, 50));
    // A slab of thickness 0.5 behind the plane drops the blue square (at z = −1) too.
    v.cut = Some(Cut {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
        thickness: 0.5,
    });
    let img = render(
        &Soup {
            tris: [
                square(1.0, 0.3, [220, 30, 30]),
                square(-1.0, 0.6, [30, 30, 220]),
            ]
            .concat(),
        },
        &v,
    )
    .unwrap();
    assert_eq!(img.pixel(50, 50), [255, 255, 255]);
}

#[test]
fn a_tilted_face_is_darker_than_a_facing_one() {
    let mut tilted = square(0.0, 0.5, [200, 200, 200]);
    for t in &mut tilted {
        for p in &mut t.p {
            // rotate 60° about the y axis
            let (x, z) = (p[0], p[2]);
            p[0] = x * 0.5 - z * 0.866;
            p[2] = x * 0.866 + z * 0.5;
        }
    }
    let img = render(&Soup { tris: tilted }, &view()).unwrap();
    let c = img.pixel(50, 50);
    // shade = 0.35 + 0.65 cos 60° = 0.675
    assert_eq!(c[0], (200.0f64 * 0.675).round() as u8, "{c:?}");
}

#[test]
fn ck_shell_seen_along_a_pentagon_shows_it_red_and_round_trips_through_png() {
    let shell = caspar_klug(1, 1, 0.9, 0.9).unwrap();
    let nb = shell.neighbours();
    let pent = nb.iter().position(|&n| n == 5).unwrap();
    let hex = nb.iter().position(|&n| n == 6).unwrap();
    let centre_of = |c: usize| {
        let mut m = [0.0; 3];
        for &j in &shell.cells[c] {
            let p = shell.pos(shell.basal(j));
            for a in 0..3 {
                m[a] += p[a];
            }
        }
        m
    };
    let soup = Soup::from_shell(&shell, Faces::default(), None);
    assert_eq!(
        soup.tris.len(),
        shell.cells.iter().map(|p| 2 * p.len()).sum::<usize>() + 4 * shell.laterals.len()
    );
    for (cell, want) in [(pent, class_color(5)), (hex, class_color(6))] {
        let d = centre_of(cell);
        let v = View {
            dir: [-d[0], -d[1], -d[2]],
            up: if d[0].abs() < 0.9 * d[1].abs().max(d[2].abs()) {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            },
            width: 120,
            height: 120,
            light: Some(d),
            ..Default::default()
        };
        let img = render(&soup, &v).unwrap();
        let c = img.pixel(60, 60);
        // Facing the light almost exactly: within a few levels of the class colour.
        for k in 0..3 {
            assert!(
                (c[k] as i32 - want[k] as i32).abs() <= 12,
                "cell {cell}: centre {c:?}, want ≈ {want:?}"
            );
        }
        assert_eq!(img.pixel(1, 1), [255, 255, 255]);
        let bytes = img.encode_png().unwrap();
        let back = image::load_from_memory(&bytes).unwrap().to_rgb8();
        assert_eq!((back.width(), back.height()), (120, 120));
        assert_eq!(back.get_pixel(60, 60).0, c);
        let back = Image {
            width: 120,
            height: 120,
            rgb: back.into_raw(),
        };
        assert_eq!(back, img);
    }
}

#[test]
fn back_faces_are_culled_only_when_asked() {
    // Counter-clockwise seen from +z: the normal points to +z, toward the eye (view along −z).
    let facing = square(0.0, 0.5, [200, 20, 20]);
    let away: Vec<Tri> = facing
        .iter()
        .map(|t| Tri {
            p: [t.p[0], t.p[2], t.p[1]],
            // (reordered corners move the edge flags; none are needed here)
            edges: [false; 3],
            ..t.clone()
        })
        .collect();
    let mut v = view();
    v.cull_back = true;
    assert_eq!(
        render(&Soup { tris: facing }, &v).unwrap().pixel(50, 50),
        [200, 20, 20]
    );
    assert_eq!(
        render(&Soup { tris: away.clone() }, &v)
            .unwrap()
            .pixel(50, 50),
        [255, 255, 255]
    );
    v.cull_back = false;
    assert_eq!(
        render(&Soup { tris: away }, &v).unwrap().pixel(50, 50),
        [200, 20, 20]
    );
}

#[test]
fn degenerate_views_are_errors() {
    let soup = Soup {
        tris: square(0.0, 0.5, [1, 2, 3]),
    };
    let mut v = view();
    v.dir = [0.0; 3];
    assert!(render(&soup, &v).is_err());
    let mut v = view();
    v.up = [0.0, 0.0, 1.0];
    assert!(render(&soup, &v).unwrap_err().contains("parallel"));
    let mut v = view();
    v.width = 0;
    assert!(render(&soup, &v).is_err());
}
