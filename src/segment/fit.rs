//! Fitting one primitive to a piece of scanned surface: an oriented box, a cylinder and a
//! sphere, each scored by the distance from the piece's surface samples to the primitive's
//! surface. The segmenter keeps the best of the three.
//!
//! The fits are least squares on the surface (a face sits at the mean of the samples on it),
//! so scan noise does not inflate the parts; where the scan has no samples on a side (a cut
//! between two pieces, a face hidden by a neighbour, a hole) the side sits at the samples'
//! extreme instead.

use nalgebra::{Matrix3, Matrix4, Rotation3, SymmetricEigen, Vector3, Vector4};

/// Surface samples: one per triangle (its centroid, unit normal and area).
#[derive(Clone, Debug, Default)]
pub struct Samples {
    pub p: Vec<Vector3<f64>>,
    pub n: Vec<Vector3<f64>>,
    pub w: Vec<f64>,
}

impl Samples {
    pub fn len(&self) -> usize {
        self.p.len()
    }

    pub fn is_empty(&self) -> bool {
        self.p.is_empty()
    }
}

/// A fitted primitive in the world. Cylinders have their axis on the rotation's z.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    Box {
        center: Vector3<f64>,
        rotation: Rotation3<f64>,
        size: [f64; 3],
    },
    Cylinder {
        center: Vector3<f64>,
        rotation: Rotation3<f64>,
        radius: f64,
        length: f64,
    },
    Sphere {
        center: Vector3<f64>,
        radius: f64,
    },
}

impl Shape {
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Sphere { .. } => "sphere",
        }
    }

    /// Unsigned distance from `p` to the primitive's surface.
    pub fn surface_distance(&self, p: &Vector3<f64>) -> f64 {
        match self {
            Shape::Box {
                center,
                rotation,
                size,
            } => box_nearest(&(rotation.inverse() * (p - center)), size).0,
            Shape::Cylinder {
                center,
                rotation,
                radius,
                length,
            } => {
                let l = rotation.inverse() * (p - center);
                let dr = (l.x * l.x + l.y * l.y).sqrt() - radius;
                let dz = l.z.abs() - length * 0.5;
                if dr > 0.0 || dz > 0.0 {
                    (dr.max(0.0).powi(2) + dz.max(0.0).powi(2)).sqrt()
                } else {
                    -dr.max(dz)
                }
            }
            Shape::Sphere { center, radius } => ((p - center).norm() - radius).abs(),
        }
    }

    /// The outward normal of the surface point nearest to `p`.
    pub fn outward_normal(&self, p: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Shape::Box {
                center,
                rotation,
                size,
            } => rotation * box_nearest(&(rotation.inverse() * (p - center)), size).1,
            Shape::Cylinder {
                center,
                rotation,
                radius,
                length,
            } => {
                let l = rotation.inverse() * (p - center);
                let rho = (l.x * l.x + l.y * l.y).sqrt();
                let dr = rho - radius;
                let dz = l.z.abs() - length * 0.5;
                let radial = if rho > 1e-12 {
                    Vector3::new(l.x / rho, l.y / rho, 0.0)
                } else {
                    Vector3::x()
                };
                let local = if dr > 0.0 && dz > 0.0 {
                    (radial * dr + Vector3::z() * (dz * l.z.signum())).normalize()
                } else if dz > dr {
                    Vector3::z() * l.z.signum()
                } else {
                    radial
                };
                rotation * local
            }
            Shape::Sphere { center, .. } => {
                let d = p - center;
                if d.norm() > 1e-12 {
                    d.normalize()
                } else {
                    Vector3::z()
                }
            }
        }
    }

    pub fn volume(&self) -> f64 {
        match self {
            Shape::Box { size, .. } => size[0] * size[1] * size[2],
            Shape::Cylinder { radius, length, .. } => {
                std::f64::consts::PI * radius * radius * length
            }
            Shape::Sphere { radius, .. } => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
        }
    }
}

/// A primitive with its fit error over the samples it was fitted to.
#[derive(Clone, Debug)]
pub struct Fit {
    pub shape: Shape,
    /// Area-weighted root mean square of the surface distance.
    pub rms: f64,
    /// Largest surface distance.
    pub max: f64,
    /// RMS over the best-fitting 90 % of the samples (by area): what decides merges and the
    /// shape, because a piece cut by VHACD can hold a sliver of its neighbour, which says
    /// nothing about whether the rest is one primitive.
    pub trimmed: f64,
    /// The distance that 90 % of the samples (by area) are within.
    pub q90: f64,
}

/// A sample whose normal points against the primitive's surface there counts as at least
/// this far off: the inside of a hollow (a shelf compartment's five inner faces) is the
/// surface of a box too, but of the empty one.
pub const FLIPPED: f64 = 0.05;

/// The distance from a sample (`p`, unit normal `n`) to `shape`'s surface, plus `slack` for
/// each unit its normal turns away from the surface's there (so `2 slack` for a sample facing
/// the other way): which part a sample belongs to, where two surfaces are about equally
/// near. Not [`FLIPPED`]'s flat 5 cm: scans have folded triangles in concave corners, and
/// such a sample belongs to the face it lies on, not to a member centimetres away.
pub fn facing_distance(shape: &Shape, p: &Vector3<f64>, n: &Vector3<f64>, slack: f64) -> f64 {
    // a box's distance and normal from one change of frame: this runs for every sample
    // against every part, several rounds
    if let Shape::Box {
        center,
        rotation,
        size,
    } = shape
    {
        let (d, local) = box_nearest(&(rotation.inverse() * (p - center)), size);
        let dot = n.dot(&(rotation * local)).clamp(-1.0, 1.0);
        return d + slack * (1.0 - dot);
    }
    let dot = n.dot(&shape.outward_normal(p)).clamp(-1.0, 1.0);
    shape.surface_distance(p) + slack * (1.0 - dot)
}

/// For a point `l` in a box's own frame (centred, `size` its edges): the unsigned distance
/// to the box's surface and the outward normal there (inside: the nearest face's).
fn box_nearest(l: &Vector3<f64>, size: &[f64; 3]) -> (f64, Vector3<f64>) {
    let h = Vector3::new(size[0] * 0.5, size[1] * 0.5, size[2] * 0.5);
    let q = l.abs() - h;
    let out = q.sup(&Vector3::zeros());
    let on = out.norm();
    let k = q.imax();
    let d = if on > 0.0 { on } else { -q[k] };
    // the direction of a gap under a picometre is noise: the nearest face's normal then
    let normal = if on > 1e-12 {
        let c = Vector3::new(l.x.signum(), l.y.signum(), l.z.signum());
        out.component_mul(&c) / on
    } else {
        Vector3::ith(k, l[k].signum())
    };
    (d, normal)
}

/// The error of `shape` over the samples `idx`.
pub fn score(shape: Shape, s: &Samples, idx: &[u32]) -> Fit {
    let (mut sum, mut wsum, mut max) = (0.0, 0.0, 0.0f64);
    let mut d2: Vec<(f64, f64)> = Vec::with_capacity(idx.len());
    for &i in idx {
        let i = i as usize;
        let mut d = shape.surface_distance(&s.p[i]);
        if s.n[i].dot(&shape.outward_normal(&s.p[i])) < -0.3 {
            d = d.max(FLIPPED);
        }
        sum += s.w[i] * d * d;
        wsum += s.w[i];
        max = max.max(d);
        d2.push((d * d, s.w[i]));
    }
    d2.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let (mut tsum, mut tw, mut q90) = (0.0, 0.0, 0.0f64);
    for (e, w) in d2 {
        if tw >= 0.9 * wsum {
            break;
        }
        tsum += e * w;
        tw += w;
        q90 = e.sqrt();
    }
    Fit {
        shape,
        rms: if wsum > 0.0 { (sum / wsum).sqrt() } else { 0.0 },
        max,
        trimmed: if tw > 0.0 { (tsum / tw).sqrt() } else { 0.0 },
        q90,
    }
}

/// Fits use at most this many samples, an even spread over the piece: a primitive has at
/// most ten parameters, and merging fits every neighbouring pair's union, so fitting on every
/// sample of a 100 k-triangle scan would cost seconds for no better answer.
pub const FIT_SAMPLES: usize = 1500;

/// At most `n` of `idx`, evenly spread (deterministic).
pub fn spread(idx: &[u32], n: usize) -> std::borrow::Cow<'_, [u32]> {
    if idx.len() <= n {
        return std::borrow::Cow::Borrowed(idx);
    }
    let step = idx.len() as f64 / n as f64;
    std::borrow::Cow::Owned((0..n).map(|k| idx[(k as f64 * step) as usize]).collect())
}

/// The best of the box, cylinder and sphere fits (smallest trimmed RMS), and all three, fitted and
/// scored on an even spread of at most [`FIT_SAMPLES`] of the samples.
pub fn best(s: &Samples, idx: &[u32], tol: f64) -> Option<(Fit, Vec<Fit>)> {
    if idx.len() < 4 {
        return None;
    }
    let idx = &*spread(idx, FIT_SAMPLES);
    // a cylinder or sphere far larger than the piece is a plane's stand-in (a board fits a
    // cylinder of radius 50 m as well as a box): it is the box's to describe
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for &i in idx {
        lo = lo.inf(&s.p[i as usize]);
        hi = hi.sup(&s.p[i as usize]);
    }
    let diag = (hi - lo).norm();
    let plausible = |f: &Fit| match f.shape {
        Shape::Box { .. } => true,
        Shape::Cylinder { radius, .. } | Shape::Sphere { radius, .. } => radius <= diag,
    };
    let mut all: Vec<Fit> = [
        fit_box(s, idx, tol),
        fit_cylinder(s, idx, tol),
        fit_sphere(s, idx),
    ]
    .into_iter()
    .flatten()
    .filter(plausible)
    .collect();
    all.sort_by(|a, b| a.trimmed.total_cmp(&b.trimmed));
    Some((all.first()?.clone(), all))
}

fn weighted_normal_tensor(s: &Samples, idx: &[u32]) -> Matrix3<f64> {
    let mut t = Matrix3::zeros();
    for &i in idx {
        let n = s.n[i as usize];
        t += n * n.transpose() * s.w[i as usize];
    }
    t
}

fn centroid(s: &Samples, idx: &[u32]) -> Vector3<f64> {
    let mut c = Vector3::zeros();
    let mut w = 0.0;
    for &i in idx {
        c += s.p[i as usize] * s.w[i as usize];
        w += s.w[i as usize];
    }
    if w > 0.0 {
        c / w
    } else {
        c
    }
}

/// Eigenvectors of a symmetric matrix, sorted by eigenvalue (ascending).
fn eigen_sorted(m: Matrix3<f64>) -> ([f64; 3], [Vector3<f64>; 3]) {
    let e = SymmetricEigen::new(m);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    (
        order.map(|k| e.eigenvalues[k]),
        order.map(|k| e.eigenvectors.column(k).into_owned().normalize()),
    )
}

/// The dominant direction among the samples' normals (sign-free): the candidate normal with
/// the most area within 20 degrees, refined by the principal axis of those normals.
fn dominant_normal(
    s: &Samples,
    idx: &[u32],
    filter: impl Fn(&Vector3<f64>) -> bool,
) -> Option<Vector3<f64>> {
    let pool: Vec<u32> = idx
        .iter()
        .copied()
        .filter(|&i| filter(&s.n[i as usize]))
        .collect();
    if pool.is_empty() {
        return None;
    }
    let cos = 20f64.to_radians().cos();
    // candidates: an even spread over the pool (deterministic)
    let stride = (pool.len() / 24).max(1);
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for &c in pool.iter().step_by(stride) {
        let m = s.n[c as usize];
        let support: f64 = pool
            .iter()
            .filter(|&&i| s.n[i as usize].dot(&m).abs() > cos)
            .map(|&i| s.w[i as usize])
            .sum();
        if best.is_none_or(|(b, _)| support > b) {
            best = Some((support, m));
        }
    }
    let (_, m) = best?;
    let inliers: Vec<u32> = pool
        .iter()
        .copied()
        .filter(|&i| s.n[i as usize].dot(&m).abs() > cos)
        .collect();
    let (_, v) = eigen_sorted(weighted_normal_tensor(s, &inliers));
    Some(v[2])
}

/// The frame of the normals' dominant directions (the first, then the dominant one across
/// it), or `None` when the samples have no normals to speak of.
pub fn dominant_frame(s: &Samples, idx: &[u32]) -> Option<[Vector3<f64>; 3]> {
    let frames = box_frames(s, idx);
    (frames.len() == 2).then(|| frames[0])
}

/// Orthonormal frames to try for a box: from the normals' dominant directions, and from the
/// principal axes of the positions.
fn box_frames(s: &Samples, idx: &[u32]) -> Vec<[Vector3<f64>; 3]> {
    let mut frames = Vec::new();
    if let Some(a1) = dominant_normal(s, idx, |_| true) {
        let perp = 20f64.to_radians().sin();
        let a2 = dominant_normal(s, idx, |n| n.dot(&a1).abs() < perp)
            .map(|v| (v - a1 * v.dot(&a1)).normalize())
            .or_else(|| {
                // one family of faces only (a plate seen from one side): the positions decide
                let c = centroid(s, idx);
                let mut cov = Matrix3::zeros();
                for &i in idx {
                    let d = s.p[i as usize] - c;
                    let d = d - a1 * d.dot(&a1);
                    cov += d * d.transpose() * s.w[i as usize];
                }
                let (_, v) = eigen_sorted(cov);
                Some((v[2] - a1 * v[2].dot(&a1)).normalize())
            });
        if let Some(a2) = a2.filter(|v| v.iter().all(|x| x.is_finite())) {
            frames.push([a1, a2, a1.cross(&a2)]);
        }
    }
    let c = centroid(s, idx);
    let mut cov = Matrix3::zeros();
    for &i in idx {
        let d = s.p[i as usize] - c;
        cov += d * d.transpose() * s.w[i as usize];
    }
    let (_, v) = eigen_sorted(cov);
    frames.push([v[2], v[1], v[2].cross(&v[1])]);
    frames
}

/// Scans are usually taken in the world's frame and members built along its axes: a fit
/// along the world axes is kept when it is within this much of the best free fit, so such
/// parts are written with rpy 0 instead of a few milliradians of noise.
fn prefer_world(free: f64, world: f64) -> bool {
    world <= free * 1.05 + 1e-4
}

/// Where one side of a slab sits along `axis`: the mean over the samples that face that way
/// and lie near the extreme, or the extreme itself where no sample faces that way.
fn side(
    s: &Samples,
    idx: &[u32],
    axis: &Vector3<f64>,
    center: &Vector3<f64>,
    sign: f64,
    tol: f64,
) -> f64 {
    let mut extreme = f64::NEG_INFINITY;
    for &i in idx {
        extreme = extreme.max(sign * (s.p[i as usize] - center).dot(axis));
    }
    let band = 3.0 * tol;
    let (mut sum, mut w) = (0.0, 0.0);
    for &i in idx {
        let i = i as usize;
        let x = sign * (s.p[i] - center).dot(axis);
        if x > extreme - band && sign * s.n[i].dot(axis) > 0.7 {
            sum += x * s.w[i];
            w += s.w[i];
        }
    }
    sign * if w > 0.0 { sum / w } else { extreme }
}

/// An oriented box: faces at the mean of the samples on them.
pub fn fit_box(s: &Samples, idx: &[u32], tol: f64) -> Option<Fit> {
    let c = centroid(s, idx);
    let mut best: Option<Fit> = None;
    let mut world: Option<Fit> = None;
    let frames = box_frames(s, idx);
    let n_free = frames.len();
    let world_frame = [Vector3::x(), Vector3::y(), Vector3::z()];
    for (k, axes) in frames.into_iter().chain([world_frame]).enumerate() {
        let is_world = k == n_free;
        let mut center = c;
        let mut size = [0.0; 3];
        for (k, a) in axes.iter().enumerate() {
            let hi = side(s, idx, a, &c, 1.0, tol);
            let lo = side(s, idx, a, &c, -1.0, tol);
            size[k] = (hi - lo).max(1e-4);
            center += a * ((hi + lo) * 0.5);
        }
        let m = Matrix3::from_columns(&axes);
        let rotation = Rotation3::from_matrix_unchecked(m);
        let fit = score(
            Shape::Box {
                center,
                rotation,
                size,
            },
            s,
            idx,
        );
        if is_world {
            world = Some(fit);
        } else if best.as_ref().is_none_or(|b| fit.trimmed < b.trimmed) {
            best = Some(fit);
        }
    }
    match (best, world) {
        (Some(b), Some(w)) if prefer_world(b.trimmed, w.trimmed) => Some(w),
        (b, w) => b.or(w),
    }
}

/// A frame whose z is `axis`.
fn frame_z(axis: Vector3<f64>) -> Rotation3<f64> {
    let helper = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let x = (helper - axis * helper.dot(&axis)).normalize();
    let y = axis.cross(&x);
    Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, axis]))
}

/// Circle through 2-D points (x, y, weight): the algebraic fit, then Gauss-Newton on the
/// geometric distance.
fn fit_circle(pts: &[(f64, f64, f64)]) -> Option<(f64, f64, f64)> {
    // x^2 + y^2 + D x + E y + F = 0
    let mut m = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for &(x, y, w) in pts {
        let row = Vector3::new(x, y, 1.0);
        m += row * row.transpose() * w;
        b -= row * ((x * x + y * y) * w);
    }
    let sol = m.lu().solve(&b)?;
    let (mut cx, mut cy) = (-sol.x * 0.5, -sol.y * 0.5);
    let mut r = (cx * cx + cy * cy - sol.z).max(0.0).sqrt();
    for _ in 0..8 {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for &(x, y, w) in pts {
            let (dx, dy) = (x - cx, y - cy);
            let d = (dx * dx + dy * dy).sqrt().max(1e-12);
            let res = d - r;
            let j = Vector3::new(-dx / d, -dy / d, -1.0);
            jtj += j * j.transpose() * w;
            jtr += j * (res * w);
        }
        let step = jtj.lu().solve(&(-jtr))?;
        cx += step.x;
        cy += step.y;
        r += step.z;
        if step.norm() < 1e-9 {
            break;
        }
    }
    (r.is_finite() && r > 0.0).then_some((cx, cy, r))
}

/// A cylinder: the axis from the normals (side normals are perpendicular to it) or from the
/// positions, the circle fitted to the side samples, the caps like a box's faces.
pub fn fit_cylinder(s: &Samples, idx: &[u32], tol: f64) -> Option<Fit> {
    let c = centroid(s, idx);
    let (_, nv) = eigen_sorted(weighted_normal_tensor(s, idx));
    let mut cov = Matrix3::zeros();
    for &i in idx {
        let d = s.p[i as usize] - c;
        cov += d * d.transpose() * s.w[i as usize];
    }
    let (_, pv) = eigen_sorted(cov);
    let mut best: Option<Fit> = None;
    let mut world: Option<Fit> = None;
    for (k, axis) in [
        nv[0],
        nv[2],
        pv[2],
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
    ]
    .into_iter()
    .enumerate()
    {
        let is_world = k >= 3;
        let rot = frame_z(axis);
        let (x, y) = (rot * Vector3::x(), rot * Vector3::y());
        let perp = 30f64.to_radians().sin();
        let mut side_pts: Vec<(f64, f64, f64)> = idx
            .iter()
            .filter(|&&i| s.n[i as usize].dot(&axis).abs() < perp)
            .map(|&i| {
                let d = s.p[i as usize] - c;
                (d.dot(&x), d.dot(&y), s.w[i as usize])
            })
            .collect();
        if side_pts.len() < 6 {
            side_pts = idx
                .iter()
                .map(|&i| {
                    let d = s.p[i as usize] - c;
                    (d.dot(&x), d.dot(&y), s.w[i as usize])
                })
                .collect();
        }
        let Some((cx, cy, radius)) = fit_circle(&side_pts) else {
            continue;
        };
        let base = c + x * cx + y * cy;
        let hi = side(s, idx, &axis, &base, 1.0, tol);
        let lo = side(s, idx, &axis, &base, -1.0, tol);
        let center = base + axis * ((hi + lo) * 0.5);
        let fit = score(
            Shape::Cylinder {
                center,
                rotation: rot,
                radius,
                length: (hi - lo).max(1e-4),
            },
            s,
            idx,
        );
        let slot = if is_world { &mut world } else { &mut best };
        if slot.as_ref().is_none_or(|b| fit.trimmed < b.trimmed) {
            *slot = Some(fit);
        }
    }
    match (best, world) {
        (Some(b), Some(w)) if prefer_world(b.trimmed, w.trimmed) => Some(w),
        (b, w) => b.or(w),
    }
}

/// A sphere: the algebraic fit, then Gauss-Newton on the geometric distance.
pub fn fit_sphere(s: &Samples, idx: &[u32]) -> Option<Fit> {
    // x.x = 2 c.x + d
    let mut m = Matrix4::zeros();
    let mut b = Vector4::zeros();
    let c0 = centroid(s, idx);
    for &i in idx {
        let p = s.p[i as usize] - c0;
        let row = Vector4::new(2.0 * p.x, 2.0 * p.y, 2.0 * p.z, 1.0);
        let w = s.w[i as usize];
        m += row * row.transpose() * w;
        b += row * (p.norm_squared() * w);
    }
    let sol = m.lu().solve(&b)?;
    let mut center = Vector3::new(sol.x, sol.y, sol.z);
    let mut r = (sol.w + center.norm_squared()).max(0.0).sqrt();
    for _ in 0..8 {
        let mut jtj = Matrix4::zeros();
        let mut jtr = Vector4::zeros();
        for &i in idx {
            let d = s.p[i as usize] - c0 - center;
            let n = d.norm().max(1e-12);
            let j = Vector4::new(-d.x / n, -d.y / n, -d.z / n, -1.0);
            let w = s.w[i as usize];
            jtj += j * j.transpose() * w;
            jtr += j * ((n - r) * w);
        }
        let step = jtj.lu().solve(&(-jtr))?;
        center += Vector3::new(step.x, step.y, step.z);
        r += step.w;
        if step.norm() < 1e-10 {
            break;
        }
    }
    (r.is_finite() && r > 0.0).then(|| {
        score(
            Shape::Sphere {
                center: center + c0,
                radius: r,
            },
            s,
            idx,
        )
    })
}
