//! Channels: the planar region bounded by a loop's contact points (the paper's channel),
//! with the free aperture beside it (`aperture.rs`). A least-squares plane
//! through the points (SVD), the 2-D convex hull of their projections, and the numbers the
//! weights need: area centroid, area, inscribed radius (centre to nearest hull edge),
//! diameter and planarity.

use nalgebra::{Matrix3xX, Vector2, Vector3};

/// A fitted plane with an in-plane basis (u along the largest spread).
#[derive(Clone, Debug)]
pub struct Plane {
    pub origin: Vector3<f64>,
    pub normal: Vector3<f64>,
    pub u: Vector3<f64>,
    pub v: Vector3<f64>,
}

impl Plane {
    /// Least-squares fit through `points` (at least 3).
    pub fn fit(points: &[Vector3<f64>]) -> Plane {
        let n = points.len().max(1) as f64;
        let origin = points.iter().sum::<Vector3<f64>>() / n;
        // the 3x3 scatter matrix has the same left singular vectors as the point matrix
        let m = Matrix3xX::from_columns(&points.iter().map(|p| p - origin).collect::<Vec<_>>());
        let svd = (&m * m.transpose()).svd(true, false);
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&a, &b| {
            svd.singular_values[b]
                .partial_cmp(&svd.singular_values[a])
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let uu = svd.u.unwrap_or_else(nalgebra::Matrix3::identity);
        let u = uu.column(idx[0]).into_owned().normalize();
        let normal = uu.column(idx[2]).into_owned().normalize();
        let v = normal.cross(&u).normalize();
        Plane {
            origin,
            normal,
            u,
            v,
        }
    }

    pub fn project(&self, p: &Vector3<f64>) -> Vector2<f64> {
        let d = p - self.origin;
        Vector2::new(d.dot(&self.u), d.dot(&self.v))
    }

    pub fn lift(&self, q: &Vector2<f64>) -> Vector3<f64> {
        self.origin + self.u * q.x + self.v * q.y
    }

    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        (p - self.origin).dot(&self.normal)
    }

    /// Turns the normal around (and v with it, keeping a right-handed basis).
    pub fn flip(&mut self) {
        self.normal = -self.normal;
        self.v = -self.v;
    }
}

/// Counter-clockwise convex hull (Andrew's monotone chain); collinear points dropped.
pub fn convex_hull(points: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let mut p: Vec<Vector2<f64>> = points.to_vec();
    p.sort_by(|a, b| {
        a.x.partial_cmp(&b.x)
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.y.partial_cmp(&b.y).unwrap_or(std::cmp::Ordering::Equal))
    });
    p.dedup_by(|a, b| (*a - *b).norm() < 1e-12);
    if p.len() < 3 {
        return p;
    }
    let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Vector2<f64>> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vector2<f64>>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for q in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 1e-15
            {
                hull.pop();
            }
            hull.push(*q);
        }
        hull.pop();
    }
    hull
}

/// Area and area centroid of a simple polygon (shoelace).
pub fn area_centroid(poly: &[Vector2<f64>]) -> (f64, Vector2<f64>) {
    let mut a = 0.0;
    let mut c = Vector2::zeros();
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let cr = p.x * q.y - q.x * p.y;
        a += cr;
        c += (p + q) * cr;
    }
    let area = a * 0.5;
    if area.abs() < 1e-15 {
        let mean = poly.iter().sum::<Vector2<f64>>() / poly.len().max(1) as f64;
        return (0.0, mean);
    }
    (area.abs(), c / (6.0 * area))
}

/// Distance from `p` to the nearest edge line of a convex polygon.
pub fn inscribed_radius(poly: &[Vector2<f64>], p: &Vector2<f64>) -> f64 {
    (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let e = b - a;
            let len = e.norm();
            if len < 1e-15 {
                (p - a).norm()
            } else {
                ((p.x - a.x) * e.y - (p.y - a.y) * e.x).abs() / len
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Is `p` inside the counter-clockwise convex polygon?
pub fn contains(poly: &[Vector2<f64>], p: &Vector2<f64>) -> bool {
    poly.len() >= 3
        && (0..poly.len()).all(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x) >= -1e-12
        })
}

pub fn diameter(points: &[Vector2<f64>]) -> f64 {
    let mut d: f64 = 0.0;
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            d = d.max((points[i] - points[j]).norm());
        }
    }
    d
}

/// A channel c_i: a loop's contact polygon with the numbers the weights need.
#[derive(Clone, Debug)]
pub struct Channel {
    pub id: usize,
    /// Index of the loop it came from.
    pub loop_index: usize,
    /// Sub-obstacles of the loop.
    pub segments: Vec<usize>,
    pub plane: Plane,
    /// Convex hull in plane coordinates (counter-clockwise about the normal).
    pub polygon: Vec<Vector2<f64>>,
    /// Area centroid, world.
    pub center: Vector3<f64>,
    pub area: f64,
    pub inscribed_radius: f64,
    pub thickness: f64,
    pub diameter: f64,
    /// The free opening the loop goes around: what w_pass, keyframes and the channel graph
    /// use (the fields above stay the paper's contact polygon).
    pub aperture: super::aperture::Aperture,
    /// Free pieces the opening's hole falls into once other parts are taken out (1 for a
    /// clear opening).
    pub pieces: usize,
}

impl Channel {
    /// Polygon vertices in the world.
    pub fn polygon_world(&self) -> Vec<Vector3<f64>> {
        self.polygon.iter().map(|q| self.plane.lift(q)).collect()
    }

    /// The aperture as the event stream and `tapom topology --json` report it.
    pub fn aperture_info(&self) -> crate::events::ApertureInfo {
        let a = &self.aperture;
        let w = |v: Vector3<f64>| [v.x, v.y, v.z];
        crate::events::ApertureInfo {
            polygon: a.polygon_world(&self.plane).into_iter().map(w).collect(),
            area: a.area,
            center: w(a.center),
            inscribed_radius: a.inscribed_radius,
            thickness: a.thickness,
        }
    }

    /// Half-length of the polygon along the plane's u axis and v axis (its bounding box).
    pub fn extents(&self) -> (f64, f64) {
        let c = self.plane.project(&self.center);
        let (mut eu, mut ev) = (0.0f64, 0.0f64);
        for p in &self.polygon {
            eu = eu.max((p.x - c.x).abs());
            ev = ev.max((p.y - c.y).abs());
        }
        (eu, ev)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_hull_area_centroid_radius() {
        let pts: Vec<Vector2<f64>> = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (0.0, 1.0),
            (1.0, 0.5),
            (1.0, 0.0),
        ]
        .iter()
        .map(|&(x, y)| Vector2::new(x, y))
        .collect();
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        let (a, c) = area_centroid(&h);
        assert!((a - 2.0).abs() < 1e-12);
        assert!((c - Vector2::new(1.0, 0.5)).norm() < 1e-12);
        assert!((inscribed_radius(&h, &c) - 0.5).abs() < 1e-12);
        assert!(contains(&h, &Vector2::new(1.9, 0.9)));
        assert!(!contains(&h, &Vector2::new(2.1, 0.5)));
        assert!((diameter(&h) - 5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn plane_fit_of_a_tilted_square() {
        let n = Vector3::new(1.0, 1.0, 0.0).normalize();
        let u = Vector3::z();
        let v = n.cross(&u);
        let pts: Vec<Vector3<f64>> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|&(a, b)| Vector3::new(3.0, 0.0, 1.0) + u * a + v * b)
            .collect();
        let pl = Plane::fit(&pts);
        assert!((pl.normal.dot(&n).abs() - 1.0).abs() < 1e-12);
        assert!(pts.iter().all(|p| pl.distance(p).abs() < 1e-12));
        assert!((pl.origin - Vector3::new(3.0, 0.0, 1.0)).norm() < 1e-12);
    }
}
