//! What a collision mesh becomes: convex hulls, one per piece, optionally after a convex
//! decomposition, each simplified to a bounded vertex count that still contains its piece.
//!
//! - **Decomposition on request.** A single concave mesh (a link with a hollow, a gripper's
//!   fork) as one hull fills its concavity, so things that fit in it "collide". VHACD (parry's)
//!   cuts it into convex pieces; it takes seconds on a real link mesh, so the pieces are
//!   cached next to the mesh (or, when that folder is read-only, under `hulls` in the user
//!   cache folder, `~/.cache/tapom` by default: [`crate::cache`]) in
//!   an OBJ named by a hash of the mesh's bytes and the parameters: an edited mesh gets a new
//!   decomposition, an unchanged one is read back.
//! - **Bounded hulls.** Scanned or CAD meshes give hulls of hundreds of vertices, and every
//!   GJK support query walks them. A hull above the bound is replaced by the intersection of
//!   a few of its own supporting planes (the biggest faces, spread over the sphere, plus the
//!   six axis planes): a polytope that contains the piece, with at most `2 K - 4` vertices for
//!   `K` planes. Its volume is reported beside the hull's and the mesh's.

use parry3d::transformation::{try_convex_hull, vhacd::VHACDParameters, vhacd::VHACD};
use std::path::{Path, PathBuf};

/// A hull's vertices and outward triangles.
pub type HullMesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);
/// Convex pieces, each as its points.
pub type Pieces = Vec<Vec<[f64; 3]>>;

/// How the URDF loader treats collision meshes.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshOptions {
    /// Links whose single-piece meshes are decomposed (VHACD); `["*"]` means every link.
    pub decompose: Vec<String>,
    /// Most vertices a collision hull keeps (at least 8).
    pub max_hull_vertices: usize,
}

/// Default vertex bound of a collision hull.
pub const MAX_HULL_VERTICES: usize = 64;

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            decompose: Vec::new(),
            max_hull_vertices: MAX_HULL_VERTICES,
        }
    }
}

impl MeshOptions {
    pub fn decomposes(&self, link: &str) -> bool {
        self.decompose.iter().any(|l| l == "*" || l == link)
    }
}

/// VHACD settings of the decomposition (part of the cache key).
const VHACD_RESOLUTION: u32 = 64;
const VHACD_MAX_HULLS: u32 = 16;
const VHACD_CONCAVITY: f32 = 0.01;
/// Bumped when the cache file's meaning changes.
const CACHE_VERSION: u32 = 1;

fn v3(p: &[f64; 3]) -> glam::Vec3 {
    glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

/// Volume enclosed by triangles (divergence theorem); for a closed, consistently oriented
/// mesh the solid's volume, for anything else only an indication.
pub fn enclosed_volume(points: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    let v = |i: u32| nalgebra::Vector3::from(points[i as usize]);
    tris.iter()
        .filter(|t| t.iter().all(|&i| (i as usize) < points.len()))
        .map(|t| v(t[0]).dot(&v(t[1]).cross(&v(t[2]))) / 6.0)
        .sum::<f64>()
        .abs()
}

/// The convex hull of `points`: its vertices and outward triangles, `None` when it has no
/// volume (fewer than 4 points, all on a plane, or not finite).
pub fn hull(points: &[[f64; 3]]) -> Option<HullMesh> {
    if points.len() < 4 || points.iter().flatten().any(|c| !c.is_finite()) {
        return None;
    }
    let pts: Vec<glam::Vec3> = points.iter().map(v3).collect();
    let (vs, tris) = try_convex_hull(&pts).ok()?;
    if tris.len() < 4 {
        return None;
    }
    let vs: Vec<[f64; 3]> = vs
        .iter()
        .map(|p| [p.x as f64, p.y as f64, p.z as f64])
        .collect();
    (enclosed_volume(&vs, &tris) > 0.0).then_some((vs, tris))
}

/// Volume of the convex hull of `points` (0 when it has none).
pub fn hull_volume(points: &[[f64; 3]]) -> f64 {
    hull(points).map_or(0.0, |(v, t)| enclosed_volume(&v, &t))
}

/// At most `max_vertices` points whose hull contains the hull of `points`: the hull's own
/// vertices when there are few enough, else the vertices of an intersection of supporting
/// planes. `None` when `points` have no hull.
pub fn bounded_hull(points: &[[f64; 3]], max_vertices: usize) -> Option<Vec<[f64; 3]>> {
    let (vs, tris) = hull(points)?;
    if vs.len() <= max_vertices {
        return Some(vs);
    }
    // V <= 2F - 4 for a polytope with F faces (equality when every vertex has degree 3)
    let most = (max_vertices + 4) / 2;
    // the greedy choice of planes is the same whatever the count: choose the most once,
    // and try ever shorter prefixes of them
    let (dirs, no_faces) = plane_directions(&vs, &tris, most);
    let mut planes = most;
    while planes >= 6 {
        let usable = !(no_faces && planes > 6 && dirs.len() < planes);
        if let Some(out) = usable
            .then(|| plane_polytope(&vs, &dirs[..planes.min(dirs.len())]))
            .flatten()
        {
            if out.len() <= max_vertices {
                return Some(out);
            }
        }
        planes -= 1;
    }
    Some(vs) // cannot happen for max_vertices >= 8 (the axis box has 8); keep the exact hull
}

/// Up to `k` plane normals for the hull (`vs`, `tris`): the six axis directions, then face
/// normals picked by area times the angle to the nearest direction already taken. Also says
/// whether the hull had no face to pick from. Each face's nearest direction is kept up to
/// date as directions are added (a 22 000-vertex hand mesh has thousands of faces).
fn plane_directions(
    vs: &[[f64; 3]],
    tris: &[[u32; 3]],
    k: usize,
) -> (Vec<nalgebra::Vector3<f64>>, bool) {
    use nalgebra::Vector3;
    let p = |i: u32| Vector3::from(vs[i as usize]);
    let mut cand: Vec<(Vector3<f64>, f64)> = tris
        .iter()
        .filter_map(|t| {
            let n = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0])));
            let a = n.norm();
            (a > 1e-15).then(|| (n / a, 0.5 * a))
        })
        .collect();
    // merge coplanar triangles so a big face counts once, with its whole area
    cand.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut faces: Vec<(Vector3<f64>, f64)> = Vec::new();
    for (n, a) in cand {
        match faces.iter_mut().find(|(m, _)| m.dot(&n) > 1.0 - 1e-9) {
            Some(f) => f.1 += a,
            None => faces.push((n, a)),
        }
    }
    let mut dirs: Vec<Vector3<f64>> = vec![
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
    ];
    let mut near: Vec<f64> = faces
        .iter()
        .map(|(n, _)| dirs.iter().map(|d| d.dot(n)).fold(-1.0f64, f64::max))
        .collect();
    while dirs.len() < k {
        let Some((i, score)) = faces
            .iter()
            .zip(&near)
            .map(|((_, a), near)| a * (1.0 - near.min(1.0)).max(0.0))
            .enumerate()
            .max_by(|x, y| x.1.total_cmp(&y.1))
        else {
            break;
        };
        if score <= 1e-12 {
            break; // every face is already covered
        }
        let d = faces[i].0;
        for ((n, _), near) in faces.iter().zip(near.iter_mut()) {
            *near = near.max(d.dot(n));
        }
        dirs.push(d);
    }
    (dirs, faces.is_empty())
}

/// The intersection of the hull's (`vs`) supporting planes with normals `dirs`.
fn plane_polytope(vs: &[[f64; 3]], dirs: &[nalgebra::Vector3<f64>]) -> Option<Vec<[f64; 3]>> {
    use nalgebra::Vector3;
    // supporting plane per direction, then the dual: the centroid at the origin, plane
    // n.x <= d becomes the point n / (d - n.c); each dual facet is a primal vertex
    let c = vs.iter().map(|v| Vector3::from(*v)).sum::<Vector3<f64>>() / vs.len() as f64;
    let dual: Vec<[f64; 3]> = dirs
        .iter()
        .map(|n| {
            let d = vs
                .iter()
                .map(|v| n.dot(&Vector3::from(*v)))
                .fold(f64::NEG_INFINITY, f64::max);
            let h = d - n.dot(&c);
            let q = n / h.max(1e-12);
            [q.x, q.y, q.z]
        })
        .collect();
    let (dv, dt) = hull(&dual)?;
    let mut out: Vec<[f64; 3]> = Vec::new();
    let scale = vs
        .iter()
        .map(|v| (Vector3::from(*v) - c).norm())
        .fold(0.0, f64::max);
    for t in &dt {
        let (a, b, e) = (
            Vector3::from(dv[t[0] as usize]),
            Vector3::from(dv[t[1] as usize]),
            Vector3::from(dv[t[2] as usize]),
        );
        let m = (b - a).cross(&(e - a));
        let h = m.dot(&a);
        if h <= 1e-15 {
            return None;
        }
        let x = c + m / h;
        if out
            .iter()
            .all(|y| (Vector3::from(*y) - x).norm() > 1e-9 * scale.max(1e-9))
        {
            out.push([x.x, x.y, x.z]);
        }
    }
    Some(out)
}

/// FNV-1a over the mesh bytes and the decomposition settings: the cache key.
fn cache_key(bytes: &[u8]) -> u64 {
    let params =
        format!("v{CACHE_VERSION} r{VHACD_RESOLUTION} n{VHACD_MAX_HULLS} c{VHACD_CONCAVITY}");
    crate::cache::fnv64(&[bytes, params.as_bytes()])
}

/// Where the decomposition of `mesh` is cached: beside it, and the user cache folder.
pub fn cache_paths(mesh: &Path) -> Result<[PathBuf; 2], String> {
    let bytes = std::fs::read(mesh).map_err(|e| format!("cannot read: {e}"))?;
    let name = format!(
        "{}.{:016x}.hulls.obj",
        mesh.file_name().unwrap_or_default().to_string_lossy(),
        cache_key(&bytes)
    );
    Ok([
        mesh.with_file_name(&name),
        crate::cache::folder().join("hulls").join(name),
    ])
}

/// The convex pieces of the mesh file `mesh` (its points and triangles, unscaled): read from
/// the cache when there, else computed by VHACD and cached. Returns the pieces' points and
/// the cache file.
pub fn decompose_cached(
    mesh: &Path,
    points: &[[f64; 3]],
    tris: &[[u32; 3]],
) -> Result<(Pieces, PathBuf), String> {
    let paths = cache_paths(mesh)?;
    for p in &paths {
        if p.exists() {
            let pieces = crate::mesh::load_pieces(p)
                .map_err(|e| format!("decomposition cache {}: {e}", p.display()))?;
            if !pieces.is_empty() {
                return Ok((pieces, p.clone()));
            }
        }
    }
    let pts: Vec<glam::Vec3> = points.iter().map(v3).collect();
    let tris: Vec<[u32; 3]> = tris
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&i| (i as usize) < pts.len()))
        .collect();
    if pts.iter().any(|p| !p.is_finite()) || tris.is_empty() {
        return Err("cannot decompose: no triangles, or a coordinate that is not finite".into());
    }
    let params = VHACDParameters {
        resolution: VHACD_RESOLUTION,
        max_convex_hulls: VHACD_MAX_HULLS,
        concavity: VHACD_CONCAVITY,
        ..Default::default()
    };
    let pieces: Pieces = VHACD::decompose(&params, &pts, &tris, false)
        .compute_convex_hulls(1)
        .into_iter()
        .map(|(vs, _)| {
            vs.iter()
                .map(|p| [p.x as f64, p.y as f64, p.z as f64])
                .collect::<Vec<_>>()
        })
        .filter(|v| v.len() >= 4)
        .collect();
    if pieces.is_empty() {
        return Err("VHACD found no convex piece".into());
    }
    let text = obj_text(&pieces, mesh);
    let mut last_err = String::new();
    for p in &paths {
        if let Some(dir) = p.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let tmp = p.with_extension("tmp");
        match std::fs::write(&tmp, &text).and_then(|_| std::fs::rename(&tmp, p)) {
            Ok(()) => return Ok((pieces, p.clone())),
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                last_err = format!("{}: {e}", p.display());
            }
        }
    }
    Err(format!("cannot write the decomposition cache ({last_err})"))
}

/// The pieces as an OBJ with one `o` per piece and the faces of each piece's hull, so any
/// viewer shows them and [`crate::mesh::load_pieces`] reads them back.
fn obj_text(pieces: &[Vec<[f64; 3]>], mesh: &Path) -> String {
    use std::fmt::Write as _;
    let mut s = format!(
        "# convex decomposition of {} by tapom (VHACD, resolution {VHACD_RESOLUTION}, at most {VHACD_MAX_HULLS} pieces)\n",
        mesh.display()
    );
    let mut base = 1;
    for (k, piece) in pieces.iter().enumerate() {
        let _ = writeln!(s, "o piece_{k}");
        let (vs, tris) = hull(piece).unwrap_or_else(|| (piece.clone(), Vec::new()));
        for v in &vs {
            let _ = writeln!(s, "v {} {} {}", v[0], v[1], v[2]);
        }
        for t in &tris {
            let _ = writeln!(s, "f {} {} {}", t[0] + base, t[1] + base, t[2] + base);
        }
        if tris.is_empty() {
            // keep every point a face of the piece, so the reader sees it in this piece
            for i in (0..vs.len()).step_by(3) {
                let j = |d: usize| base as usize + (i + d).min(vs.len() - 1);
                let _ = writeln!(s, "f {} {} {}", j(0), j(1), j(2));
            }
        }
        base += vs.len() as u32;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a sphere of radius 1 (a golden spiral).
    fn sphere(n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let a = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                [r * a.cos(), r * a.sin(), z]
            })
            .collect()
    }

    #[test]
    fn a_cube_hull_has_volume_one_and_stays_as_it_is() {
        let mut cube = Vec::new();
        for x in [0.0, 1.0] {
            for y in [0.0, 1.0] {
                for z in [0.0, 1.0] {
                    cube.push([x, y, z]);
                }
            }
        }
        cube.push([0.5, 0.5, 0.5]); // interior: not a hull vertex
        assert!((hull_volume(&cube) - 1.0).abs() < 1e-6);
        let b = bounded_hull(&cube, 8).expect("hull");
        assert_eq!(b.len(), 8);
        assert!(hull(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]]).is_none());
    }

    #[test]
    fn a_bounded_hull_keeps_its_bound_and_contains_the_piece() {
        let pts = sphere(600);
        let exact = hull_volume(&pts);
        // 4/3 pi for the ball, a little less for 600 points on it
        assert!((exact - 4.18879).abs() < 0.05, "{exact}");
        for bound in [8, 16, 32, 64] {
            let b = bounded_hull(&pts, bound).expect("hull");
            assert!(
                b.len() <= bound,
                "{} vertices for a bound of {bound}",
                b.len()
            );
            // every original point lies inside (or on) the bounded hull
            let (bv, bt) = hull(&b).expect("bounded hull has volume");
            let p = |i: u32| nalgebra::Vector3::from(bv[i as usize]);
            for q in &pts {
                let q = nalgebra::Vector3::from(*q);
                for t in &bt {
                    let n = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0])));
                    assert!(n.dot(&(q - p(t[0]))) <= 1e-6 * n.norm(), "{q:?} outside");
                }
            }
            let v = enclosed_volume(&bv, &bt);
            assert!(v >= exact - 1e-9, "bound {bound}: {v} < {exact}");
            if bound == 64 {
                assert!(v < 1.12 * exact, "64 vertices: {v} against {exact}");
            }
            if bound == 8 {
                // the axis box of the unit ball
                assert!(v < 8.0 + 1e-6, "{v}");
            }
        }
    }
}
