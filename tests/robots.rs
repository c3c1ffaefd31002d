//! Redundant arms and public robot descriptions (issue 15, items 5 and 6).
//!
//! - Numeric IK on 7-DOF arms: random valid configurations (in limits, collision-free in
//!   their scene) -> FK pose -> IK must give back a valid solution that reaches the pose to
//!   1e-6 for at least 99 % of the poses. On a 7-DOF URDF written here (always runs) and on
//!   example-robot-data's Panda.
//! - Every scene in `scenes/robots/` (public descriptions from example-robot-data, found
//!   through ROS_PACKAGE_PATH) loads, has a valid start and goal, and is planned by
//!   RRT-Connect and TAPOM with a fixed seed and iteration budgets; the path passes the dense
//!   re-check.
//!
//! The package is optional: `pip install example-robot-data` and ROS_PACKAGE_PATH set to its
//! `cmeel.prefix/share` folder. Without it the tests that need it print why and pass, except
//! under TAPOM_CI (set by `.ci/run`), where they fail.

mod common;

use rand::{Rng, SeedableRng};
use std::path::PathBuf;
use tapom::collision::{Checker, StateStatus};
use tapom::events::NullObserver;
use tapom::math::pose_error;
use tapom::planning::{self, PlanOptions, PlannerKind};
use tapom::trajectory::dense_check;
use tapom::Scene;

/// A 7-DOF arm with the Panda's joint frames and limits, and its own primitive geometry: a
/// capsule per link, so folded configurations collide with the arm itself.
const ARM7_URDF: &str = r#"<robot name="arm7">
  <link name="l0"><collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.08" length="0.2"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 -0.1"/><geometry><capsule radius="0.05" length="0.1"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0 -0.15 0" rpy="1.5707963267948966 0 0"/><geometry><capsule radius="0.05" length="0.15"/></geometry></collision></link>
  <link name="l3"><collision><origin xyz="0.04 0 -0.06"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="l4"><collision><origin xyz="-0.04 0.19 0" rpy="1.5707963267948966 0 0"/><geometry><capsule radius="0.045" length="0.2"/></geometry></collision></link>
  <link name="l5"><collision><origin xyz="0 0 -0.12"/><geometry><capsule radius="0.04" length="0.1"/></geometry></collision></link>
  <link name="l6"><collision><origin xyz="0.044 0 0"/><geometry><sphere radius="0.045"/></geometry></collision></link>
  <link name="l7"><collision><origin xyz="0 0 0.06"/><geometry><cylinder radius="0.04" length="0.08"/></geometry></collision></link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><origin xyz="0 0 0.333"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="1" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-1.7628" upper="1.7628" effort="1" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="1" velocity="2"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-3.0718" upper="-0.0698" effort="1" velocity="2"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="1" velocity="2"/></joint>
  <joint name="j6" type="revolute"><parent link="l5"/><child link="l6"/><origin rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-0.0175" upper="3.7525" effort="1" velocity="2"/></joint>
  <joint name="j7" type="revolute"><parent link="l6"/><child link="l7"/><origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" effort="1" velocity="2"/></joint>
  <joint name="jt" type="fixed"><parent link="l7"/><child link="tool"/><origin xyz="0 0 0.2"/></joint>
</robot>"#;

/// The arm alone with a short rod at its tool, no obstacles: validity is limits and
/// self-collision (rod included).
const ARM7_SCENE: &str = r#"name = "arm7"
[robot]
urdf = "arm7.urdf"
tip = "tool"
ik = "numeric"
[object]
shape = "box"
size = [0.2, 0.03, 0.03]
grasp = { xyz = [0, 0, 0.02] }
[query]
start = [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
goal = [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
"#;

/// Uniform in the limits until valid.
fn random_valid(c: &Checker, limits: &[(f64, f64)], rng: &mut impl Rng) -> Vec<f64> {
    loop {
        let q: Vec<f64> = limits
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        if c.is_valid(&q) {
            return q;
        }
    }
}

/// Round trip over `n` random valid configurations of the scene's arm; returns the rate
/// of poses given back a valid solution on the pose (1e-6 m and rad), after checking every
/// returned solution is in limits and on the pose.
fn round_trip(scene: &Scene, n: usize, seed: u64) -> f64 {
    let robot = &scene.robot;
    assert_eq!(robot.dof(), 7, "a redundant arm");
    let c = scene.checker();
    let limits = robot.limits();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut solved = 0;
    let mut failed = Vec::new();
    for _ in 0..n {
        let q = random_valid(&c, &limits, &mut rng);
        let target = robot.fk_tip(&q);
        // no hint: the planner's hint is a nearby state, this asks for any solution
        let sols = scene
            .ik
            .solve_accepting(robot, &target, None, &mut rng, |s| c.is_valid(s));
        for s in &sols {
            let (dp, dr) = pose_error(&robot.fk_tip(s), &target);
            assert!(
                dp < 1e-6 && dr < 1e-6,
                "{s:?} misses {q:?}: {dp} m {dr} rad"
            );
            for (j, (&v, &(lo, hi))) in s.iter().zip(&limits).enumerate() {
                assert!(lo <= v && v <= hi, "joint {j}: {v} outside [{lo}, {hi}]");
            }
        }
        if sols.iter().any(|s| c.is_valid(s)) {
            solved += 1;
        } else {
            failed.push(q);
        }
    }
    let rate = solved as f64 / n as f64;
    println!(
        "{}: {solved}/{n} poses ({:.1} %) given a valid IK solution; first misses: {:?}",
        scene.name,
        100.0 * rate,
        &failed[..failed.len().min(3)]
    );
    rate
}

#[test]
fn seven_dof_round_trip_on_a_urdf_of_its_own() {
    let dir = common::temp_files(&[("arm7.urdf", ARM7_URDF), ("arm7.toml", ARM7_SCENE)]);
    let scene = Scene::load(dir.path().join("arm7.toml")).unwrap();
    assert_eq!(scene.ik.name(), "numeric");
    // the rod is long enough to hit the arm: some random states are invalid
    let c = scene.checker();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let limits = scene.robot.limits();
    let invalid = (0..500)
        .filter(|_| {
            let q: Vec<f64> = limits
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..=hi))
                .collect();
            !c.is_valid(&q)
        })
        .count();
    assert!(invalid > 10, "only {invalid}/500 random states collide");
    let rate = round_trip(&scene, 400, 11);
    assert!(rate >= 0.99, "{:.1} % < 99 %", 100.0 * rate);
}

#[test]
fn seven_dof_ik_is_deterministic_and_lands_near_the_hint() {
    let dir = common::temp_files(&[("arm7.urdf", ARM7_URDF), ("arm7.toml", ARM7_SCENE)]);
    let scene = Scene::load(dir.path().join("arm7.toml")).unwrap();
    let robot = &scene.robot;
    let q = [0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4];
    let target = robot.fk_tip(&q);
    let solve = |seed| {
        scene.ik.solve(
            robot,
            &target,
            Some(&q),
            &mut rand_pcg::Pcg64::seed_from_u64(seed),
        )
    };
    assert_eq!(solve(5), solve(5), "same seed, same solutions");
    // from the answer itself the first descent stays there (the null-space pull is towards
    // the hint)
    let first = &solve(5)[0];
    let d: f64 = first.iter().zip(&q).map(|(a, b)| (a - b).abs()).sum();
    assert!(d < 1e-9, "{first:?} is {d} from the hint");
    // a redundant arm has many solutions per pose: restarts find distinct ones
    assert!(solve(5).len() >= 3, "{:?}", solve(5));
    // from a hint 0.2 rad off in every joint, the hint's descent lands at least as near the
    // hint as the configuration the pose came from (which is sqrt(7) * 0.2 rad away)
    let hint: Vec<f64> = q.iter().map(|v| v + 0.2).collect();
    let near = &scene.ik.solve(
        robot,
        &target,
        Some(&hint),
        &mut rand_pcg::Pcg64::seed_from_u64(1),
    )[0];
    let (dp, dr) = pose_error(&robot.fk_tip(near), &target);
    assert!(dp < 1e-6 && dr < 1e-6);
    let dist = near
        .iter()
        .zip(&hint)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        dist <= 7f64.sqrt() * 0.2 + 1e-6,
        "{near:?} is {dist} rad from the hint"
    );
}

#[test]
fn panda_round_trip() {
    if common::example_robot_data("panda_round_trip").is_none() {
        return;
    }
    let scene = Scene::load(common::scene_path("robots/panda_window.toml")).unwrap();
    assert_eq!(scene.ik.name(), "numeric");
    let rate = round_trip(&scene, 300, 7);
    assert!(rate >= 0.99, "{:.1} % < 99 %", 100.0 * rate);
}

fn robot_scenes() -> Vec<PathBuf> {
    let dir = common::root().join("scenes/robots");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

fn plan_opts(planner: PlannerKind, seed: u64) -> PlanOptions {
    PlanOptions::new(planner, seed)
}

#[test]
fn every_public_robot_scene_plans_through_its_window() {
    if common::example_robot_data("every_public_robot_scene_plans_through_its_window").is_none() {
        return;
    }
    let scenes = robot_scenes();
    assert!(scenes.len() >= 3, "{scenes:?}");
    let doc = std::fs::read_to_string(common::root().join("scenes/README.md")).unwrap();
    for path in &scenes {
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        assert!(
            doc.contains(&format!("`robots/{stem}`")),
            "scenes/README.md does not document robots/{stem}"
        );
        let scene = Scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let checker = scene.checker();
        scene.validate_query(&checker).unwrap();
        // the start and goal are on opposite sides of the window's plane: the rod must pass
        // through (object centres' x straddles the frame's x)
        let frame_x = scene.parts[0].pose.translation.x;
        let xs = [&scene.start, &scene.goal].map(|q| scene.object_pose(q).translation.x);
        assert!(
            xs[0] < frame_x - 0.1 && xs[1] > frame_x + 0.05,
            "{stem}: object x {xs:?} vs frame {frame_x}"
        );
        let mut p = scene.params.clone();
        p.b_min_iters = 300;
        p.time_limit = 60.0;
        for planner in [PlannerKind::RrtConnect, PlannerKind::Tapom] {
            let r = planning::plan(
                &scene,
                &checker,
                &p,
                &plan_opts(planner, 1),
                &mut NullObserver,
            );
            assert!(
                r.success,
                "{stem} {}: stage {:?} {:?}",
                r.planner,
                r.stage,
                r.info.get("failure")
            );
            assert_eq!(r.recheck_failures, 0);
            let t = r.trajectory.as_ref().unwrap();
            assert_eq!(t.points.first(), Some(&scene.start));
            assert_eq!(t.points.last(), Some(&scene.goal));
            let rep = dense_check(&checker, &t.points, 1e-4);
            assert!(rep.valid, "{stem} {}: {:?}", r.planner, rep.first_invalid);
            println!(
                "{stem} {}: {} waypoints, {:.3} s, {} checks",
                r.planner, r.waypoints, r.time_s, r.collision_checks
            );
        }
    }
}

#[test]
fn a_package_url_that_does_not_resolve_names_the_field() {
    let dir = common::temp_files(&[(
        "s.toml",
        &ARM7_SCENE.replace("arm7.urdf", "package://no-such-package/robot.urdf"),
    )]);
    let e = Scene::load(dir.path().join("s.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("robot.urdf") && e.contains("no-such-package"),
        "{e}"
    );
    assert!(e.contains("ROS_PACKAGE_PATH"), "{e}");
}

#[test]
fn locked_joints_become_fixed_and_bad_ones_name_the_field() {
    let scene_with = |lock: &str| {
        ARM7_SCENE.replace(
            "ik = \"numeric\"",
            &format!("ik = \"numeric\"\nlocked_joints = {{ {lock} }}"),
        )
    };
    let load = |lock: &str| {
        let text = scene_with(lock);
        let dir = common::temp_files(&[("arm7.urdf", ARM7_URDF), ("s.toml", &text)]);
        Scene::load(dir.path().join("s.toml"))
    };
    // locking j7 at 0.5 leaves six joints, and the tip sits where the 7-joint arm puts it
    // with j7 = 0.5
    let six = load("j7 = 0.5").map_err(|e| e.to_string());
    let Err(e) = &six else {
        panic!("a 6-value query for a 6-joint arm should not load: {six:?}")
    };
    assert!(
        e.contains("query.start") && e.contains("needs 6 values"),
        "{e}"
    );
    let dir = common::temp_files(&[("arm7.urdf", ARM7_URDF)]);
    let urdf = dir.path().join("arm7.urdf");
    let full = tapom::robot::Robot::from_urdf(&urdf, "tool").unwrap();
    let locked =
        tapom::robot::Robot::from_urdf_locked(&urdf, "tool", &[("j7".into(), 0.5)]).unwrap();
    assert_eq!(locked.dof(), 6);
    let q6 = [0.3, -0.5, 0.2, -2.0, 0.1, 1.8];
    let (dp, dr) = pose_error(
        &locked.fk_tip(&q6),
        &full.fk_tip(&[0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.5]),
    );
    assert!(dp < 1e-12 && dr < 1e-12, "{dp} {dr}");
    for (lock, field) in [
        ("j7 = 3.5", "robot.locked_joints.j7"),
        ("nope = 0.0", "robot.locked_joints.nope"),
        ("jt = 0.0", "robot.locked_joints.jt"),
    ] {
        let e = load(lock).unwrap_err().to_string();
        assert!(e.contains(field), "{lock}: {e}");
    }
    assert!(load("j7 = 3.5")
        .unwrap_err()
        .to_string()
        .contains("outside its limits"));
}

/// Every public robot is drawn as it looks: each link's visual meshes (STL, COLLADA) are
/// read without a warning, every link with a `<visual>` gets mesh instances of its own, and
/// the materials give the robots more than one colour. (What the colours are is checked on
/// a fixture by hand, tests/look.rs.)
#[test]
fn every_public_robot_is_drawn_from_its_visual_meshes() {
    use tapom::draw::{DrawList, MeshCache, Paint, RobotGeometry, Shape, ROBOT_COLOR};
    if common::example_robot_data("every_public_robot_is_drawn_from_its_visual_meshes").is_none() {
        return;
    }
    for path in robot_scenes() {
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let scene = Scene::load(&path).unwrap();
        let summary = tapom::robot::visual::VisualSummary::of(&scene.robot.links);
        assert!(summary.meshes >= scene.robot.dof(), "{stem}: {summary:?}");
        assert!(summary.missing.is_empty(), "{stem}: {summary:?}");
        let mut cache = MeshCache::default();
        let mut list = DrawList::new();
        let paint = Paint::Look { base: ROBOT_COLOR };
        list.robot(
            &scene,
            &scene.start,
            paint,
            RobotGeometry::Visual,
            &mut cache,
        );
        assert!(cache.warnings.is_empty(), "{stem}: {:?}", cache.warnings);
        let meshes: Vec<_> = list
            .instances
            .iter()
            .filter(|i| matches!(i.shape, Shape::Mesh(_)))
            .collect();
        assert!(
            meshes.len() >= summary.meshes,
            "{stem}: {} instances",
            meshes.len()
        );
        let triangles: usize = cache.meshes.iter().map(|m| m.indices.len() / 3).sum();
        let mut colors: Vec<[u32; 4]> = meshes
            .iter()
            .map(|i| i.color.map(|c| (c * 1000.0) as u32))
            .collect();
        colors.sort();
        colors.dedup();
        println!(
            "{stem}: {} visual meshes, {} parts, {triangles} triangles, {} colours",
            summary.meshes,
            meshes.len(),
            colors.len()
        );
        assert!(
            triangles > 1000 * scene.robot.dof(),
            "{stem}: {triangles} triangles"
        );
        // measured: Jaco 3, Panda 8, UR5 10, xArm7 2 (its URDF's white and grey materials)
        assert!(colors.len() >= 2, "{stem}: one colour");
    }
}

/// The best separation of two posed convex shapes found along many directions (each a
/// proof: min over A of a.n - max over B of b.n), in f64 from parry's support points.
fn separation(
    pa: &parry3d::math::Pose,
    a: &parry3d::shape::SharedShape,
    pb: &parry3d::math::Pose,
    b: &parry3d::shape::SharedShape,
) -> f64 {
    let (Some(ma), Some(mb)) = (a.as_support_map(), b.as_support_map()) else {
        return f64::NEG_INFINITY;
    };
    let gap = |n: glam::DVec3| {
        let nf = n.as_vec3();
        let x = ma.support_point(pa, -nf).as_dvec3();
        let y = mb.support_point(pb, nf).as_dvec3();
        x.dot(n) - y.dot(n)
    };
    let k = 4000;
    let mut best = (f64::NEG_INFINITY, glam::DVec3::X);
    for i in 0..k {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / k as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = i as f64 * 2.399_963_229_728_653;
        let n = glam::DVec3::new(r * phi.cos(), r * phi.sin(), z);
        let g = gap(n);
        if g > best.0 {
            best = (g, n);
        }
    }
    // refine around the best direction
    let mut step = 0.05;
    while step > 1e-6 {
        let mut moved = false;
        for d in [
            glam::DVec3::X,
            -glam::DVec3::X,
            glam::DVec3::Y,
            -glam::DVec3::Y,
            glam::DVec3::Z,
            -glam::DVec3::Z,
        ] {
            let n = (best.1 + d * step).normalize();
            let g = gap(n);
            if g > best.0 {
                best = (g, n);
                moved = true;
            }
        }
        if !moved {
            step *= 0.5;
        }
    }
    best.0
}

/// The hull kernel (`collision/hull.rs`: hill-climbing support points, f32 GJK) against the
/// parry reference on every public mesh robot: the same valid / invalid answer on uniform
/// states and on states near contact. Where they differ, the fast checker's "free" is proven
/// by an independent separating direction or confirmed by parry's distance query (parry's
/// intersection test and distance query disagree there), or parry's distance puts the pair
/// within 0.1 mm of contact (a tie); and a tie is rare. (On the Jaco the answers differ on
/// several percent of near-contact states, all of them states parry's distance calls free.)
/// A shape's world vertices when it is a polytope (a hull or a box), in f64.
fn polytope(
    pose: &parry3d::math::Pose,
    shape: &parry3d::shape::SharedShape,
) -> Option<Vec<glam::DVec3>> {
    let local: Vec<glam::Vec3> = if let Some(h) = shape.as_convex_polyhedron() {
        h.points().to_vec()
    } else if let Some(c) = shape.as_cuboid() {
        let e = c.half_extents;
        (0..8)
            .map(|k| {
                glam::Vec3::new(
                    if k & 1 == 0 { -e.x } else { e.x },
                    if k & 2 == 0 { -e.y } else { e.y },
                    if k & 4 == 0 { -e.z } else { e.z },
                )
            })
            .collect()
    } else {
        return None;
    };
    Some(
        local
            .iter()
            .map(|p| pose.transform_point(*p).as_dvec3())
            .collect(),
    )
}

/// The separating axis theorem for two convex polytopes, in f64, from their vertices: the
/// largest gap between their projections over every face normal of either hull and every
/// cross product of an edge of one with an edge of the other. For polytopes that set holds a
/// separating axis whenever one exists, so a negative result is a proven overlap (by at least
/// that depth along every axis) and a positive one a proven gap: an oracle independent of
/// parry's GJK and of the fast checker's.
fn sat_gap(a: &[glam::DVec3], b: &[glam::DVec3]) -> f64 {
    let faces_and_edges = |pts: &[glam::DVec3]| {
        let f: Vec<glam::Vec3> = pts.iter().map(|p| p.as_vec3()).collect();
        let (v, tris) = parry3d::transformation::convex_hull(&f);
        let v: Vec<glam::DVec3> = v.iter().map(|p| p.as_dvec3()).collect();
        let mut normals = Vec::new();
        let mut edges = Vec::new();
        for t in &tris {
            let (p, q, r) = (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
            if let Some(n) = (q - p).cross(r - p).try_normalize() {
                normals.push(n);
            }
            for (x, y) in [(p, q), (q, r), (r, p)] {
                if let Some(e) = (y - x).try_normalize() {
                    edges.push(e);
                }
            }
        }
        (normals, edges)
    };
    let (na, ea) = faces_and_edges(a);
    let (nb, eb) = faces_and_edges(b);
    let gap = |n: glam::DVec3| {
        let (mut amin, mut amax, mut bmin, mut bmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in a {
            let d = p.dot(n);
            amin = amin.min(d);
            amax = amax.max(d);
        }
        for p in b {
            let d = p.dot(n);
            bmin = bmin.min(d);
            bmax = bmax.max(d);
        }
        (bmin - amax).max(amin - bmax)
    };
    let mut best = f64::MIN;
    for n in na.iter().chain(&nb) {
        best = best.max(gap(*n));
    }
    for x in &ea {
        for y in &eb {
            if let Some(n) = x.cross(*y).try_normalize() {
                best = best.max(gap(n));
            }
        }
    }
    best
}

#[test]
fn the_hull_kernel_agrees_with_parry_on_mesh_robots() {
    use tapom::collision::samples::{near_contact_states, random_states};
    if common::example_robot_data("the_hull_kernel_agrees_with_parry_on_mesh_robots").is_none() {
        return;
    }
    let mut robots = 0;
    for path in robot_scenes() {
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let c = scene.checker();
        let hulls = c.compiled.hulls.iter().filter(|h| h.is_some()).count();
        assert!(hulls > 0, "{}: no hull shapes", scene.name);
        robots += 1;
        let reference = c.reference();
        let mut states = random_states(&c, 2000, 11);
        let near = near_contact_states(&c, 2000, 12);
        assert!(near.len() > 1000, "{}: {} near", scene.name, near.len());
        states.extend(near);
        let (mut invalid, mut differ, mut worst, mut proven_free, mut ties) = (0, 0, 0.0f64, 0, 0);
        let (mut sat_checked, mut sat_free, mut sat_worst) = (0, 0, f64::MAX);
        for q in &states {
            let (fast, slow) = (c.check_state(q), reference.check_state(q));
            invalid += !slow.is_valid() as usize;
            if fast.is_valid() == slow.is_valid() {
                continue;
            }
            differ += 1;
            let StateStatus::Collision { a, b } = (if fast.is_valid() { &slow } else { &fast })
            else {
                panic!("{}: q = {q:?}: fast {fast}, reference {slow}", scene.name)
            };
            let d = reference.distance_between(q, a, b).unwrap();
            // fast free: proven by an independent separating direction (parry's own support
            // points, a linear scan, in f64) for every shape pair
            let proven = fast.is_valid() && {
                let (sa, sb) = (reference.posed_shapes(q, a), reference.posed_shapes(q, b));
                sa.iter()
                    .all(|(pa, x)| sb.iter().all(|(pb, y)| separation(pa, x, pb, y) > 1e-6))
            };
            proven_free += proven as usize;
            // the separating axis theorem settles polytope pairs (hulls, boxes) exactly: what
            // the fast checker calls free must have a proven gap
            if fast.is_valid() {
                let (sa, sb) = (reference.posed_shapes(q, a), reference.posed_shapes(q, b));
                let mut settled = true;
                let mut gap = f64::MAX;
                for (pa, x) in &sa {
                    for (pb, y) in &sb {
                        match (polytope(pa, x), polytope(pb, y)) {
                            (Some(u), Some(v)) => gap = gap.min(sat_gap(&u, &v)),
                            _ => settled = false,
                        }
                    }
                }
                if settled {
                    sat_checked += 1;
                    sat_worst = sat_worst.min(gap);
                    // measured: all 1 038 of them apart (4 000 states per robot, the closest
                    // 1.5 micrometres), so there parry's intersection test is wrong
                    assert!(
                        gap > 0.0,
                        "{}: q = {q:?}: the fast checker calls {a:?}-{b:?} free, but they \
                         overlap by {gap:.3e} m (separating axis theorem)",
                        scene.name
                    );
                    sat_free += (gap > 0.0) as usize;
                }
            }
            // or parry's distance query sides with the fast checker against parry's own
            // intersection test (which reports contact at up to millimetres on some hulls)
            let distance_sides = fast.is_valid() && d > 0.0;
            // else a tie: parry's distance within 0.1 mm of contact (where it can be off by
            // more than that: tests in collision/hull.rs)
            ties += !(proven || distance_sides) as usize;
            assert!(
                proven || distance_sides || d.abs() < 1e-4,
                "{}: q = {q:?}: fast {fast}, reference {slow}, parry's distance {d}",
                scene.name
            );
            worst = worst.max(d);
        }
        println!(
            "{}: {} hull shapes, {} states, {invalid} invalid, {differ} where the answers \
             differ (parry's distance there up to {worst:.2e} m; {proven_free} proven free \
             by an independent separating direction, {ties} ties; {sat_checked} polytope \
             pairs settled by the separating axis theorem, {sat_free} of them apart, the \
             closest {sat_worst:.2e} m)",
            scene.name,
            hulls,
            states.len()
        );
        assert!(
            invalid > 100 && invalid < states.len() - 100,
            "{}",
            scene.name
        );
        assert!(ties * 200 <= states.len(), "{}: {ties} ties", scene.name);
    }
    assert!(robots >= 4, "{robots} robot scenes");
}
