//! Shared BVM test fixtures.
#![allow(dead_code)]

use bubbly::bvm::mesh::{Body, BodyKind, BvmMesh, FaceKind, Polygon};

/// Unit cube (volume 1), faces counter-clockwise from outside.
pub fn cube_corners(offset: f64) -> (Vec<f64>, Vec<Vec<usize>>) {
    let mut x = Vec::new();
    for i in 0..8 {
        x.push((i & 1) as f64 - 0.5 + offset);
        x.push(((i >> 1) & 1) as f64 - 0.5);
        x.push(((i >> 2) & 1) as f64 - 0.5);
    }
    let faces = vec![
        vec![0, 2, 3, 1], // z = -1/2
        vec![4, 5, 7, 6], // z = +1/2
        vec![0, 1, 5, 4], // y = -1/2
        vec![2, 6, 7, 3], // y = +1/2
        vec![0, 4, 6, 2], // x = -1/2
        vec![1, 3, 7, 5], // x = +1/2
    ];
    (x, faces)
}

pub fn cube(gamma: f64) -> BvmMesh {
    let (x, faces) = cube_corners(0.0);
    let polys = faces
        .into_iter()
        .map(|corners| Polygon {
            kind: FaceKind::Basal,
            cells: [Some(0), None],
            bodies: [Some(0), None],
            corners,
            tension: gamma,
        })
        .collect();
    BvmMesh::from_polygons(
        x,
        8,
        polys,
        vec![Body {
            kind: BodyKind::Cell(0),
            target: 1.0,
        }],
    )
    .unwrap()
}
