//! Helpers shared by the integration tests: temporary scenes and small test robots.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn scene_path(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

/// A one-joint robot: a prismatic joint along x carrying a 0.5 m cube, so collision answers
/// are exact binary fractions.
pub const SLIDER_URDF: &str = include_str!("../fixtures/slider.urdf");

/// A planar three-link arm (revolute about z) whose last link can fold back onto the first.
pub const FOLDER_URDF: &str = r#"<robot name="folder">
  <link name="l0"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.05" length="0.5"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.05" length="0.3"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.05" length="0.4"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
</robot>"#;

/// Writes `files` (name, content) into a fresh temporary folder.
pub fn temp_files(files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    for (name, content) in files {
        let p = dir.path().join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).expect("mkdir");
        }
        std::fs::write(p, content).expect("write");
    }
    dir
}

/// A scene TOML for the slider robot with one obstacle box of `size` at `x`.
pub fn slider_scene(obstacle_x: f64, start: f64, goal: f64) -> String {
    format!(
        r#"name = "slider"
[robot]
urdf = "slider.urdf"
tip = "tool"
[object]
shape = "box"
size = [0.25, 0.0625, 0.0625]
grasp = {{ xyz = [0, 0, 0.25] }}
[[obstacles]]
name = "wall"
[[obstacles.parts]]
name = "block"
shape = "box"
size = [0.5, 0.5, 0.5]
xyz = [{obstacle_x}, 0, 0]
[query]
start = [{start}]
goal = [{goal}]
"#
    )
}

pub fn tapom() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_tapom"))
}

/// Runs `tapom` with `args`, requires exit code 0 (showing stderr otherwise) and parses its
/// standard output as one JSON object.
pub fn tapom_json<I, S>(args: I) -> serde_json::Value
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let out = tapom().args(args).output().expect("tapom runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

pub fn path_str(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// An independent f64 bound on the distance between two parties of a collision at `q`,
/// on the checker's own (f32) shape poses: (lower, upper). Each shape is a core (point,
/// segment, box or cylinder) swept by a radius, and the distance from a point to any core
/// is closed form. A segment is sampled densely; a cylinder's surface is searched by
/// branch and bound over patches (the distance is 1-Lipschitz, so a patch's centre value
/// less its radius bounds the patch from below). The sampled minimum is an upper bound and
/// the bound a lower one. Two boxes go through the separating axis theorem. `None` when
/// a shape is a hull.
pub fn independent_distance(
    c: &tapom::collision::Checker,
    q: &[f64],
    a: &tapom::collision::Who,
    b: &tapom::collision::Who,
) -> Option<(f64, f64)> {
    use nalgebra::{Matrix3, Vector3};
    use tapom::collision::Who;
    type V = Vector3<f64>;
    #[derive(Clone, Copy)]
    enum C {
        P(V),
        S(V, V),
        B(V, Matrix3<f64>, V),
        /// centre, unit axis, half height, radius (the solid, radius 0 around it)
        Cyl(V, V, f64, f64),
    }
    let v = |p: glam::Vec3| V::new(p.x as f64, p.y as f64, p.z as f64);
    let core =
        |pose: &parry3d::math::Pose, shape: &parry3d::shape::SharedShape| -> Option<(C, f64)> {
            let t = v(pose.translation);
            if let Some(ball) = shape.as_ball() {
                return Some((C::P(t), ball.radius as f64));
            }
            if let Some(cap) = shape.as_capsule() {
                return Some((
                    C::S(v(*pose * cap.segment.a), v(*pose * cap.segment.b)),
                    cap.radius as f64,
                ));
            }
            let m = glam::Mat3::from_quat(pose.rotation);
            if let Some(cyl) = shape.as_cylinder() {
                return Some((
                    C::Cyl(
                        t,
                        v(m.y_axis).normalize(),
                        cyl.half_height as f64,
                        cyl.radius as f64,
                    ),
                    0.0,
                ));
            }
            if let Some(cub) = shape.as_cuboid() {
                let r = Matrix3::from_columns(&[v(m.x_axis), v(m.y_axis), v(m.z_axis)]);
                return Some((C::B(t, r, v(cub.half_extents)), 0.0));
            }
            None
        };
    let shapes = |w: &Who| c.reference().posed_shapes(q, w);
    let point_to = |p: &V, c: &C| -> f64 {
        match c {
            C::P(x) => (p - x).norm(),
            C::S(a, b) => {
                let d = b - a;
                let t = ((p - a).dot(&d) / d.norm_squared().max(1e-300)).clamp(0.0, 1.0);
                (p - (a + d * t)).norm()
            }
            C::B(ctr, r, h) => {
                let l = r.transpose() * (p - ctr);
                V::new(
                    (l.x.abs() - h.x).max(0.0),
                    (l.y.abs() - h.y).max(0.0),
                    (l.z.abs() - h.z).max(0.0),
                )
                .norm()
            }
            C::Cyl(ctr, u, hh, r) => {
                let w = p - ctr;
                let y = w.dot(u);
                let radial = (w - u * y).norm();
                V::new((radial - r).max(0.0), (y.abs() - hh).max(0.0), 0.0).norm()
            }
        }
    };
    // (lower, upper) of min over the surface of `cyl` of point_to(., other)
    let cylinder_search = |cyl: &C, other: &C| -> (f64, f64) {
        let C::Cyl(ctr, u, hh, r) = *cyl else {
            unreachable!()
        };
        let e1 = u
            .cross(&if u.x.abs() < 0.9 { V::x() } else { V::y() })
            .normalize();
        let e2 = u.cross(&e1);
        // patch: (kind, a0, a1, b0, b1); kind 0 side (theta, y), 1/2 disks (theta, rho)
        let at = |k: u8, th: f64, x: f64| -> V {
            let radial = e1 * th.cos() + e2 * th.sin();
            match k {
                0 => ctr + radial * r + u * x,
                1 => ctr + radial * x + u * hh,
                _ => ctr + radial * x - u * hh,
            }
        };
        let radius = |k: u8, t0: f64, t1: f64, x0: f64, x1: f64| -> f64 {
            let dt = 0.5 * (t1 - t0);
            match k {
                0 => ((r * dt).powi(2) + (0.5 * (x1 - x0)).powi(2)).sqrt() + r * dt * dt,
                _ => 0.5 * (x1 - x0) + x1 * dt,
            }
        };
        // a min-heap on the patch's lower bound
        struct Patch(f64, u8, f64, f64, f64, f64);
        impl PartialEq for Patch {
            fn eq(&self, o: &Self) -> bool {
                self.0 == o.0
            }
        }
        impl Eq for Patch {}
        impl PartialOrd for Patch {
            fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
                Some(self.cmp(o))
            }
        }
        impl Ord for Patch {
            fn cmp(&self, o: &Self) -> std::cmp::Ordering {
                o.0.total_cmp(&self.0)
            }
        }
        let mut heap: std::collections::BinaryHeap<Patch> = Default::default();
        let mut upper = f64::INFINITY;
        let push = |heap: &mut std::collections::BinaryHeap<Patch>,
                    upper: &mut f64,
                    k: u8,
                    t0: f64,
                    t1: f64,
                    x0: f64,
                    x1: f64| {
            let val = point_to(&at(k, 0.5 * (t0 + t1), 0.5 * (x0 + x1)), other);
            *upper = upper.min(val);
            heap.push(Patch(val - radius(k, t0, t1, x0, x1), k, t0, t1, x0, x1));
        };
        let tau = std::f64::consts::TAU;
        for i in 0..64 {
            let (t0, t1) = (tau * i as f64 / 64.0, tau * (i + 1) as f64 / 64.0);
            push(&mut heap, &mut upper, 0, t0, t1, -hh, hh);
            push(&mut heap, &mut upper, 1, t0, t1, 0.0, r);
            push(&mut heap, &mut upper, 2, t0, t1, 0.0, r);
        }
        let mut lower = f64::NEG_INFINITY;
        for _ in 0..400_000 {
            // the patch with the smallest lower bound
            let Some(Patch(lb, k, t0, t1, x0, x1)) = heap.pop() else {
                break;
            };
            lower = lb;
            if upper - lb < 1e-7 {
                break;
            }
            let (tm, xm) = (0.5 * (t0 + t1), 0.5 * (x0 + x1));
            for (a0, a1) in [(t0, tm), (tm, t1)] {
                for (b0, b1) in [(x0, xm), (xm, x1)] {
                    push(&mut heap, &mut upper, k, a0, a1, b0, b1);
                }
            }
        }
        (lower.min(upper), upper)
    };
    let mut best: Option<(f64, f64)> = None;
    let mut merge = |lo: f64, hi: f64| {
        best = Some(best.map_or((lo, hi), |(l, u): (f64, f64)| (l.min(lo), u.min(hi))));
    };
    for (pa, sa) in shapes(a) {
        for (pb, sb) in shapes(b) {
            let (ca, ra) = core(&pa, &sa)?;
            let (cb, rb) = core(&pb, &sb)?;
            match (ca, cb) {
                (C::S(s0, s1), other) | (other, C::S(s0, s1)) => {
                    let n = 200_000;
                    let mut m = f64::INFINITY;
                    for k in 0..=n {
                        m = m.min(point_to(&(s0 + (s1 - s0) * (k as f64 / n as f64)), &other));
                    }
                    let half_step = 0.5 * (s1 - s0).norm() / n as f64;
                    merge(m - half_step - ra - rb, m - ra - rb);
                }
                (C::P(p), other) | (other, C::P(p)) => {
                    let d = point_to(&p, &other) - ra - rb;
                    merge(d, d);
                }
                (C::Cyl(..), _) => {
                    let (lo, hi) = cylinder_search(&ca, &cb);
                    merge(lo - rb, hi - rb);
                }
                (_, C::Cyl(..)) => {
                    let (lo, hi) = cylinder_search(&cb, &ca);
                    merge(lo - ra, hi - ra);
                }
                (C::B(c1, r1, h1), C::B(c2, r2, h2)) => {
                    // the separating axis theorem, in f64: the largest gap over the 15
                    // axes is a lower bound when positive; no positive gap proves overlap
                    let (a, b) = (
                        [r1.column(0), r1.column(1), r1.column(2)],
                        [r2.column(0), r2.column(1), r2.column(2)],
                    );
                    let mut axes: Vec<V> =
                        a.iter().chain(b.iter()).map(|x| x.into_owned()).collect();
                    for x in &a {
                        for y in &b {
                            let n = x.cross(y);
                            if n.norm() > 1e-9 {
                                axes.push(n.normalize());
                            }
                        }
                    }
                    let t = c2 - c1;
                    let gap = axes
                        .iter()
                        .map(|n| {
                            let ra: f64 = (0..3).map(|k| h1[k] * a[k].dot(n).abs()).sum();
                            let rb: f64 = (0..3).map(|k| h2[k] * b[k].dot(n).abs()).sum();
                            t.dot(n).abs() - ra - rb
                        })
                        .fold(f64::NEG_INFINITY, f64::max);
                    // parry's closest points are points of the two boxes: an upper bound
                    let d = parry3d::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref())
                        .map(|r| r.distance as f64)
                        .unwrap_or(f64::INFINITY);
                    merge(gap, if gap < 0.0 { gap } else { d });
                }
            }
        }
    }
    best
}

/// The ROS_PACKAGE_PATH entry that holds example-robot-data (the public robot descriptions
/// `scenes/robots/` names), if any.
pub fn package_root() -> Option<PathBuf> {
    let v = std::env::var_os("ROS_PACKAGE_PATH")?;
    std::env::split_paths(&v).find(|p| p.join("example-robot-data/robots").is_dir())
}

/// The folder holding `example-robot-data`, or `None` after printing why the caller skips
/// (a failure under TAPOM_CI).
pub fn example_robot_data(test: &str) -> Option<PathBuf> {
    let found = package_root();
    if found.is_none() {
        let why = "example-robot-data not found: no ROS_PACKAGE_PATH entry holds \
                   example-robot-data/robots (pip install example-robot-data; \
                   ROS_PACKAGE_PATH=<site-packages>/cmeel.prefix/share)";
        if std::env::var_os("TAPOM_CI").is_some() {
            panic!("TAPOM_CI is set but {why}");
        }
        eprintln!("skipping {test}: {why}");
    }
    found
}
