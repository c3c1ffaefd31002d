//! Mutation fuzzing of every input format tapom reads: scene TOML, URDF, ignore file, SRDF,
//! STL, OBJ and trajectory JSON. Shared by `tests/fuzz.rs` (a short run in CI) and
//! `benches/fuzz.rs` (100 000 inputs per format).
//!
//! Each input is a bundled or hand-written file with one to four stacked mutations: a number
//! swapped for an extreme one (1e30, NaN, -0, 2^64, ...), bytes flipped, spans deleted or
//! duplicated, markup inserted, the file cut short, or two seeds spliced. It then goes the
//! way a user's file goes: a scene is loaded and its checker built and asked about start and
//! goal (one in `topology_every` also through the high-level analysis); a URDF or mesh becomes
//! a robot whose self-collision matrix is sampled; an ignore file or SRDF is read by a scene;
//! a trajectory is validated against a scene and re-checked. Three things count as failures:
//! a panic, an error that does not name the file it is about, and an input that takes longer
//! than [`HANG`]. Each failing input is saved for replay.

#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tapom::collision::matrix;
use tapom::robot::Robot;
use tapom::trajectory::Trajectory;
use tapom::Scene;

/// An input that runs this long counts as a hang.
pub const HANG: Duration = Duration::from_secs(10);

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One input format: its seeds, the file name inputs are written to, and what is done with
/// an input.
pub struct Target {
    pub name: &'static str,
    pub file: &'static str,
    pub seeds: Vec<Vec<u8>>,
    run: fn(&Path, &Ctx) -> Result<(), String>,
}

/// What the runs of one format found.
#[derive(Debug, Default)]
pub struct Report {
    pub name: &'static str,
    pub inputs: usize,
    pub accepted: usize,
    pub refused: usize,
    /// (message, saved input)
    pub panics: Vec<(String, PathBuf)>,
    /// Errors that do not name the file: (message, saved input).
    pub unnamed: Vec<(String, PathBuf)>,
    pub hangs: Vec<(Duration, PathBuf)>,
    pub slowest: Duration,
    pub total: Duration,
}

impl Report {
    pub fn failures(&self) -> usize {
        self.panics.len() + self.unnamed.len() + self.hangs.len()
    }
}

/// Fixed files the targets point their inputs at.
pub struct Ctx {
    dir: PathBuf,
    /// How often a loaded scene also runs the high-level analysis.
    pub topology_every: usize,
    counter: std::cell::Cell<usize>,
}

fn abs(p: &str) -> String {
    root().join(p).to_string_lossy().into_owned()
}

/// The window scene with its robot given by absolute path and `extra` in `[robot]`.
fn window_scene(extra: &str) -> String {
    let text = std::fs::read_to_string(root().join("scenes/window.toml")).expect("window");
    text.replace(
        "urdf = \"../assets/robots/ur5e.urdf\"",
        &format!("urdf = {:?}\n{extra}", abs("assets/robots/ur5e.urdf")),
    )
}

/// A URDF whose one moving link carries the mesh `file`.
fn mesh_urdf(file: &str) -> String {
    format!(
        r#"<robot name="m">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="arm"><collision><origin xyz="0.5 0 0"/><geometry><mesh filename="{file}" scale="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="hand"><collision><origin xyz="1.2 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="arm"/><child link="hand"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>"#
    )
}

fn cube_obj(pieces: usize) -> String {
    let mut s = String::from("# VHACD-style pieces\nmtllib none.mtl\n");
    for k in 0..pieces {
        s += &format!("o hull_{k}\n");
        let x0 = 3.0 * k as f64;
        for z in [0.0, 1.0] {
            for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                s += &format!("v {} {y} {z}\n", x0 + x);
            }
        }
        let b = 8 * k;
        for f in [
            [1, 2, 3],
            [1, 3, 4],
            [5, 6, 7],
            [5, 7, 8],
            [1, 2, 6],
            [1, 6, 5],
            [4, 3, 7],
            [4, 7, 8],
        ] {
            s += &format!("f {} {} {}\n", b + f[0], b + f[1], b + f[2]);
        }
    }
    s
}

fn tetra_triangles() -> Vec<[[f32; 3]; 3]> {
    let v = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
        .iter()
        .map(|t| [v[t[0]], v[t[1]], v[t[2]]])
        .collect()
}

fn ascii_stl() -> String {
    let mut s = String::from("solid tetra\n");
    for t in tetra_triangles() {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for p in t {
            s += &format!("      vertex {} {} {}\n", p[0], p[1], p[2]);
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid tetra\n"
}

fn binary_stl() -> Vec<u8> {
    let tris = tetra_triangles();
    let mut b = vec![0u8; 80];
    b.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend([0u8; 12]);
        for p in t {
            for c in p {
                b.extend(c.to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    b
}

const SRDF_SEED: &str = r#"<?xml version="1.0"?>
<robot name="ur5e">
  <group name="manipulator"><chain base_link="base_link" tip_link="tool0"/></group>
  <group_state name="home" group="manipulator"><joint name="elbow_joint" value="0"/></group_state>
  <disable_collisions link1="base_link_inertia" link2="shoulder_link" reason="Adjacent"/>
  <disable_collisions link1="shoulder_link" link2="upper_arm_link" reason="Adjacent"/>
  <!-- a comment -->
  <disable_collisions link1="wrist_1_link" link2="wrist_3_link" reason="Default"/>
</robot>
"#;

const IGNORE_SEED: &str = r#"# written by tapom robot
[[disable]]
link1 = "base_link_inertia"
link2 = "shoulder_link"
reason = "adjacent"

[[disable]]
link1 = "wrist_1_link"
link2 = "wrist_3_link"
reason = "default"
"#;

/// Start, middle and goal of the window scene with times, velocities and accelerations
/// (tapom's format), and the same as a ROS JointTrajectory: files `tapom check` accepts.
fn trajectory_seeds() -> Vec<Vec<u8>> {
    let scene = Scene::load(root().join("scenes/window.toml")).expect("window");
    let mid: Vec<f64> = scene
        .start
        .iter()
        .zip(&scene.goal)
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let n = scene.start.len();
    let t = Trajectory {
        joint_names: scene.robot.joint_names(),
        points: vec![scene.start.clone(), mid.clone(), scene.goal.clone()],
        times: Some(vec![0.0, 1.0, 2.0]),
        velocities: Some(vec![vec![0.0; n], vec![0.1; n], vec![0.0; n]]),
        accelerations: Some(vec![vec![0.0; n]; 3]),
    };
    let mut ros = format!(
        "{{\"header\": {{\"frame_id\": \"\"}}, \"joint_names\": {:?}, \"points\": [",
        scene.robot.joint_names()
    );
    for (k, p) in [&scene.start, &mid, &scene.goal].iter().enumerate() {
        ros += &format!(
            "{}{{\"positions\": {:?}, \"velocities\": {:?}, \"accelerations\": {:?}, \"time_from_start\": {{\"sec\": {k}, \"nanosec\": 500000000}}}}",
            if k > 0 { ", " } else { "" },
            p,
            vec![0.0; n],
            vec![0.0; n]
        );
    }
    ros += "]}";
    vec![
        serde_json::to_string_pretty(&t).expect("json").into_bytes(),
        ros.into_bytes(),
    ]
}

impl Ctx {
    pub fn new(dir: &Path) -> Ctx {
        let dir = dir.to_path_buf();
        std::fs::create_dir_all(&dir).expect("fuzz dir");
        Ctx {
            dir,
            topology_every: 100,
            counter: std::cell::Cell::new(0),
        }
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.dir.join(name);
        std::fs::write(&p, text).expect("write fixture");
        p
    }
}

/// Every target with its seeds.
pub fn targets() -> Vec<Target> {
    let mut scenes = Vec::new();
    let mut names: Vec<PathBuf> = std::fs::read_dir(root().join("scenes"))
        .expect("scenes")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    for p in names {
        let text = std::fs::read_to_string(&p).expect("scene");
        scenes.push(
            text.replace("\"../assets/", &format!("\"{}/", abs("assets")))
                .replace("\"witnesses/", &format!("\"{}/", abs("scenes/witnesses")))
                .into_bytes(),
        );
    }
    let mut urdfs = Vec::new();
    for p in [
        "assets/robots/ur5e.urdf",
        "assets/robots/abb_irb4600_60_205.urdf",
        "tests/fixtures/slider.urdf",
    ] {
        urdfs.push(std::fs::read(root().join(p)).expect("urdf"));
    }
    let matrix = std::fs::read_to_string(root().join("tests/fixtures/matrix.urdf")).expect("m");
    urdfs.push(
        matrix
            .replace("SLIDE_LO", "-0.2")
            .replace("SLIDE_HI", "0.2")
            .into_bytes(),
    );
    let ignores = vec![
        std::fs::read(root().join("assets/robots/ur5e.ignore.toml")).expect("ignore"),
        IGNORE_SEED.as_bytes().to_vec(),
    ];
    vec![
        Target {
            name: "scene",
            file: "scene.toml",
            seeds: scenes,
            run: run_scene,
        },
        Target {
            name: "urdf",
            file: "robot.urdf",
            seeds: urdfs,
            run: run_urdf,
        },
        Target {
            name: "ignore",
            file: "pairs.ignore.toml",
            seeds: ignores,
            run: run_ignore,
        },
        Target {
            name: "srdf",
            file: "robot.srdf",
            seeds: vec![SRDF_SEED.as_bytes().to_vec()],
            run: run_srdf,
        },
        Target {
            name: "stl",
            file: "mesh.stl",
            seeds: vec![ascii_stl().into_bytes(), binary_stl()],
            run: run_stl,
        },
        Target {
            name: "obj",
            file: "mesh.obj",
            seeds: vec![cube_obj(2).into_bytes(), cube_obj(1).into_bytes()],
            run: run_obj,
        },
        Target {
            name: "dae",
            file: "mesh.dae",
            seeds: vec![
                std::fs::read(root().join("tests/fixtures/look/meshes/hand.dae")).expect("dae"),
            ],
            run: run_mesh,
        },
        Target {
            name: "trajectory",
            file: "path.json",
            seeds: trajectory_seeds(),
            run: run_trajectory,
        },
    ]
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

fn run_scene(p: &Path, ctx: &Ctx) -> Result<(), String> {
    let scene = Scene::load(p).map_err(err)?;
    let checker = scene.checker();
    let _ = checker.check_state(&scene.start);
    let _ = checker.check_state(&scene.goal);
    let n = ctx.counter.get() + 1;
    ctx.counter.set(n);
    if n.is_multiple_of(ctx.topology_every.max(1)) {
        let budget = tapom::planning::budget::Budget::seconds(2.0);
        let _ = tapom::topology::analyze_within(
            &scene,
            &checker,
            &scene.params,
            0,
            &budget,
            &mut tapom::events::NullObserver,
        );
    }
    Ok(())
}

/// A robot from a URDF: its IK solver, and a small self-collision matrix (collision model,
/// both checkers, the pair proofs).
fn robot_from(p: &Path) -> Result<(), String> {
    let text = String::from_utf8_lossy(&std::fs::read(p).map_err(err)?).into_owned();
    // the tip is the first of the seeds' tip links the file names that loads as a chain;
    // with none named, tapom's own error for "tool0" is the answer
    let mut last = Robot::from_urdf(p, "tool0").map_err(err);
    for tip in ["far", "tool", "hand"] {
        if last.is_ok() || !text.contains(&format!("\"{tip}\"")) {
            continue;
        }
        last = Robot::from_urdf(p, tip).map_err(err);
    }
    let robot = last?;
    let _ = tapom::robot::IkSolver::new(&robot, "auto");
    let _ = matrix::compute(&robot, 8, 0);
    Ok(())
}

fn run_urdf(p: &Path, _: &Ctx) -> Result<(), String> {
    robot_from(p)
}

fn run_ignore(p: &Path, ctx: &Ctx) -> Result<(), String> {
    let scene = ctx.write(
        "ignore_scene.toml",
        &window_scene(&format!("ignore_file = {:?}", p.to_string_lossy())),
    );
    Scene::load(scene).map(|_| ()).map_err(err)
}

fn run_srdf(p: &Path, ctx: &Ctx) -> Result<(), String> {
    let scene = ctx.write(
        "srdf_scene.toml",
        &window_scene(&format!("srdf = {:?}", p.to_string_lossy())),
    );
    Scene::load(scene).map(|_| ()).map_err(err)
}

/// A mesh as a link's collision geometry (through a URDF), then as its visual mesh (read,
/// scaled and smoothed, as the viewer draws it; an unreadable one is a warning naming it).
fn run_mesh(p: &Path, ctx: &Ctx) -> Result<(), String> {
    let urdf = ctx.write(
        "mesh_robot.urdf",
        &mesh_urdf(&p.file_name().unwrap_or_default().to_string_lossy()),
    );
    let collision = robot_from(&urdf);
    let mut cache = tapom::draw::MeshCache::default();
    if cache.visual("link", p, [1.0, 2.0, 1.0]).is_none() {
        return Err(cache.warnings.join("; "));
    }
    collision
}

fn run_stl(p: &Path, ctx: &Ctx) -> Result<(), String> {
    run_mesh(p, ctx)
}

fn run_obj(p: &Path, ctx: &Ctx) -> Result<(), String> {
    run_mesh(p, ctx)
}

fn run_trajectory(p: &Path, _: &Ctx) -> Result<(), String> {
    thread_local! {
        static WINDOW: Scene = Scene::load(root().join("scenes/window.toml")).expect("window");
    }
    WINDOW.with(|scene| {
        let (t, _ros) = Trajectory::load_any(p).map_err(err)?;
        t.validate(p, scene).map_err(err)?;
        let limits = tapom::planning::timing::Limits::of(&scene.robot, 1.0);
        let _ = tapom::trajectory::check_limits(&t, &limits, 0.01);
        let checker = scene.checker();
        let _ = tapom::trajectory::dense_check_motion(
            &checker,
            &t,
            1e-2,
            tapom::trajectory::OnInvalid::Stop,
            None,
        );
        // the certified motion check reads the same values (speed bounds, the range within
        // the joint limits) and must end as fast on absurd ones
        let _ = tapom::trajectory::certified_check_motion(
            &checker,
            &t,
            tapom::trajectory::OnInvalid::Stop,
            None,
        );
        Ok(())
    })
}

/// Numbers a mutation swaps in.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-0.0",
    "1",
    "-1",
    "1e30",
    "-1e30",
    "1e-30",
    "1e308",
    "1e309",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "4294967296",
    "18446744073709551616",
    "-9223372036854775809",
    "0.5",
    "1e4",
    "10001",
    "3.4e38",
    "1e-45",
    "\"x\"",
    "[]",
    "",
];

/// Fragments a mutation inserts.
const FRAGMENTS: &[&str] = &[
    "\"",
    "'",
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    "\n",
    "<",
    ">",
    "/>",
    "</robot>",
    "<link name=\"x\"/>",
    "<joint name=\"j\" type=\"revolute\">",
    "\n[[obstacles]]\n",
    "\n[[obstacles.parts]]\n",
    "\n[robot]\n",
    "\n[[disable]]\n",
    "o piece\n",
    "g group\n",
    "f 1 2 3\n",
    "f -1 -2 -3\n",
    "v 1e30 0 0\n",
    "v nan 0 0\n",
    "vertex 1e30 0 0\n",
    "facet normal 0 0 0\n",
    "\u{0}",
    "\u{feff}",
    "é",
    "\\u0000",
    "{\"a\":",
    "null",
    "true",
    "#",
    "&amp;",
    "&#0;",
    "]]>",
];

/// Byte ranges of the numbers in `b`.
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let starts = c.is_ascii_digit()
            || ((c == b'-' || c == b'.') && b.get(i + 1).is_some_and(|d| d.is_ascii_digit()));
        if starts && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
            let j = i
                + 1
                + b[i + 1..]
                    .iter()
                    .take_while(|&&d| d.is_ascii_digit() || b".eE-+".contains(&d))
                    .count();
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// One to four stacked mutations of a seed.
pub fn mutate<R: Rng>(rng: &mut R, seeds: &[Vec<u8>]) -> Vec<u8> {
    let mut b = seeds[rng.random_range(0..seeds.len())].clone();
    for _ in 0..rng.random_range(1..=4) {
        let n = b.len();
        match rng.random_range(0..9) {
            0..=2 => {
                let nums = numbers(&b);
                if !nums.is_empty() {
                    let (s, e) = nums[rng.random_range(0..nums.len())];
                    let with = NUMBERS[rng.random_range(0..NUMBERS.len())].as_bytes();
                    b.splice(s..e, with.iter().copied());
                }
            }
            3 if n > 0 => {
                let i = rng.random_range(0..n);
                b[i] = rng.random();
            }
            4 if n > 0 => {
                let s = rng.random_range(0..n);
                let e = (s + rng.random_range(1..64)).min(n);
                b.drain(s..e);
            }
            5 if n > 0 => {
                let s = rng.random_range(0..n);
                let e = (s + rng.random_range(1..256)).min(n);
                let span: Vec<u8> = b[s..e].to_vec();
                let at = rng.random_range(0..=n);
                b.splice(at..at, span);
            }
            6 => {
                let at = rng.random_range(0..=n);
                let f = FRAGMENTS[rng.random_range(0..FRAGMENTS.len())].as_bytes();
                b.splice(at..at, f.iter().copied());
            }
            7 if n > 0 => b.truncate(rng.random_range(0..n)),
            8 => {
                let other = &seeds[rng.random_range(0..seeds.len())];
                if !other.is_empty() && n > 0 {
                    let cut = rng.random_range(0..n);
                    let from = rng.random_range(0..other.len());
                    b.truncate(cut);
                    b.extend_from_slice(&other[from..]);
                }
            }
            _ => {}
        }
    }
    b
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "(no message)".into())
}

/// Runs `inputs` mutated inputs of `t` (seed `seed`) in `dir`; failing inputs are copied to
/// `dir/failures`.
pub fn run(t: &Target, inputs: usize, seed: u64, dir: &Path) -> Report {
    let ctx = Ctx::new(dir);
    let failures = dir.join("failures");
    let input = dir.join(t.file);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut r = Report {
        name: t.name,
        ..Default::default()
    };
    let save = |i: usize, bytes: &[u8]| -> PathBuf {
        std::fs::create_dir_all(&failures).expect("failures dir");
        let p = failures.join(format!("{}-{i}-{}", t.name, t.file));
        std::fs::write(&p, bytes).expect("save failure");
        p
    };
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let start = Instant::now();
    for i in 0..inputs {
        let bytes = mutate(&mut rng, &t.seeds);
        std::fs::write(&input, &bytes).expect("write input");
        let t0 = Instant::now();
        let out = catch_unwind(AssertUnwindSafe(|| (t.run)(&input, &ctx)));
        let dt = t0.elapsed();
        r.inputs += 1;
        r.slowest = r.slowest.max(dt);
        if dt > HANG {
            r.hangs.push((dt, save(i, &bytes)));
        }
        match out {
            Ok(Ok(())) => r.accepted += 1,
            Ok(Err(msg)) => {
                r.refused += 1;
                if !msg.contains(t.file) && !msg.contains("mesh_robot.urdf") {
                    r.unnamed.push((msg, save(i, &bytes)));
                }
            }
            Err(p) => r.panics.push((panic_message(p.as_ref()), save(i, &bytes))),
        }
    }
    r.total = start.elapsed();
    std::panic::set_hook(hook);
    r
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:<10} {:>7} inputs: {:>6} accepted, {:>7} refused, {} panics, {} unnamed errors, {} hangs; slowest {:.1} ms, {:.0} inputs/s",
            self.name,
            self.inputs,
            self.accepted,
            self.refused,
            self.panics.len(),
            self.unnamed.len(),
            self.hangs.len(),
            self.slowest.as_secs_f64() * 1e3,
            self.inputs as f64 / self.total.as_secs_f64().max(1e-9)
        )?;
        for (m, p) in self.panics.iter().take(5) {
            write!(f, "\n    panic: {m} ({})", p.display())?;
        }
        for (m, p) in self.unnamed.iter().take(5) {
            write!(f, "\n    unnamed: {m} ({})", p.display())?;
        }
        for (d, p) in self.hangs.iter().take(5) {
            write!(f, "\n    hang: {:.1} s ({})", d.as_secs_f64(), p.display())?;
        }
        Ok(())
    }
}
