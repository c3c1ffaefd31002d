//! Command-line front end. Exit codes: 0 success; 1 a check failed (an invalid trajectory,
//! or no valid IK solution); 2 bad input (the message names the file, field and value).

mod bench;
mod check;
mod ik;
mod info;
mod params;
mod plan;
mod robot;
mod segment;
mod topology;
mod view;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "tapom",
    version,
    about = "Topology-guided motion planning for arms carrying elongated objects"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once per run
enum Command {
    /// Robot, object, obstacles, and the validity of start and goal.
    Info {
        scene: PathBuf,
        /// One JSON object instead of the readable summary.
        #[arg(long)]
        json: bool,
    },
    /// Re-check a trajectory densely; exits 1 at the first invalid state.
    Check {
        scene: PathBuf,
        trajectory: PathBuf,
        /// Largest joint step (rad) between checked states.
        #[arg(long, default_value_t = 1e-4)]
        resolution: f64,
        /// Prove every segment free with the certified check (clearance bounds that hold
        /// between states) instead of sampling it at --resolution.
        #[arg(long)]
        certified: bool,
        /// Do not require the trajectory to start at query.start and end at query.goal.
        #[arg(long)]
        any_endpoints: bool,
        /// Share by which velocities and accelerations may exceed the limits (URDF velocity;
        /// URDF acceleration, else the scene's planner.joint_acceleration).
        #[arg(long, default_value_t = tapom::planning::LIMIT_TOLERANCE)]
        limit_tolerance: f64,
        /// One JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
    },
    /// High-level analysis: contact graph, loops, channels, channel graph, ranked paths.
    Topology {
        scene: PathBuf,
        /// One JSON object instead of the readable summary.
        #[arg(long)]
        json: bool,
        /// Seed of every random choice (pose and edge sampling).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write every stage to this rerun recording (.rrd; feature `rerun`).
        #[arg(long, conflicts_with = "connect")]
        rrd: Option<PathBuf>,
        /// Stream every stage live to a running rerun viewer (default address: a local `rerun`).
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_VIEWER)]
        connect: Option<String>,
        #[command(flatten)]
        params: params::ParamOverrides,
    },
    /// Plan the scene's query; exits 1 when no path is found.
    Plan {
        scene: PathBuf,
        /// tapom, tapom-no-highlevel, tapom-no-prioritize, rrt-connect, rrt, prm, lazy-prm, est, rrt-star
        #[arg(long, default_value = "tapom")]
        planner: String,
        /// Seed of every random choice.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Write the timed trajectory here (tapom's JSON: points, times, velocities,
        /// accelerations at every time-parameterisation grid point).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the timed trajectory as a ROS trajectory_msgs/JointTrajectory (JSON),
        /// sampled at --rate.
        #[arg(long, value_name = "FILE")]
        joint_trajectory: Option<PathBuf>,
        /// Samples per second of --joint-trajectory (the last one exactly at the end).
        #[arg(
            long,
            value_name = "HZ",
            default_value_t = 100.0,
            requires = "joint_trajectory",
            allow_negative_numbers = true
        )]
        rate: f64,
        /// Write the time parameterisation's geometric path, grid, limits and duration as
        /// JSON (for scripts/toppra_reference.py).
        #[arg(long, value_name = "FILE")]
        timing_path: Option<PathBuf>,
        /// One JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
        /// Keep the raw path (no shortcutting).
        #[arg(long)]
        no_smooth: bool,
        /// Edge check: "certified" (default) or "discrete" (at planner.motion_resolution).
        #[arg(long, default_value = "certified")]
        motion: String,
        /// Re-check of the returned path and of its timed motion: "certified" (default;
        /// every edge and spline segment proven free by clearance bounds) or "dense" (every
        /// state at most --recheck-resolution apart, as `tapom check` runs it).
        #[arg(long, default_value = "certified")]
        recheck: String,
        /// Joint step (rad) of `--recheck dense`.
        #[arg(long, value_name = "RAD", default_value_t = 1e-4)]
        recheck_resolution: f64,
        /// Write every stage and the trajectory to this rerun recording (.rrd; feature `rerun`).
        #[arg(long, conflicts_with = "connect")]
        rrd: Option<PathBuf>,
        /// Stream every stage and the trajectory live to a running rerun viewer.
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_VIEWER)]
        connect: Option<String>,
        #[command(flatten)]
        params: params::ParamOverrides,
    },
    /// Rerun the paper's comparison: every (scene, planner, trial) with seed S0 + trial, written
    /// as runs.csv, summary.json/.md, OMPL benchmark logs and plots. `bench merge DIR...`
    /// joins shards.
    Bench(bench::BenchArgs),
    /// List what a rerun recording holds: rows per entity path and the blueprint's entities,
    /// read back with rerun's own decoder (feature `rerun`); for scripts that check recordings.
    Rrd {
        file: PathBuf,
        /// One JSON object instead of the list.
        #[arg(long)]
        json: bool,
    },
    /// The desktop app: segment obstacles, inspect the topology, step the planner (feature
    /// `viewer`). Without a scene it opens the bundled `scenes/segment.toml`.
    View { scene: Option<PathBuf> },
    /// Render a scene offscreen to a PNG with the app's renderer (no window needed; feature
    /// `viewer`). Layers with keyframes, trees or the trajectory run TAPOM first.
    Render {
        scene: PathBuf,
        /// The PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// Comma-separated: grid, obstacles, meshes, robot, contacts, loops, channels, graph,
        /// paths, keyframes, trees, trajectory, or all.
        #[arg(long, default_value = "grid,obstacles,meshes,robot,channels,paths")]
        layers: String,
        /// Image size WxH in pixels.
        #[arg(long, default_value = "1280x800")]
        size: String,
        /// yaw,pitch,distance[,x,y,z] (degrees, metres); default: frame the scene.
        #[arg(long, allow_hyphen_values = true)]
        camera: Option<String>,
        /// Seed of the planner run (when a layer needs one).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Where along the trajectory the robot is drawn (0 = start, 1 = goal).
        #[arg(long, default_value_t = 0.5)]
        at: f64,
        /// Segment every mesh obstacle without parts first (`tapom segment`'s defaults) and
        /// draw the scene with the proposed parts: the scan's before and after.
        #[arg(long)]
        segment: bool,
    },
    /// Propose boxes, cylinders and spheres for every obstacle that has a mesh and no parts
    /// (every obstacle with a mesh with --replace) and write the scene with them to OUT,
    /// keeping its text and comments. Prints each part's shape and fit error.
    Segment {
        scene: PathBuf,
        /// The scene file to write (may be the input itself).
        #[arg(long)]
        out: PathBuf,
        /// Segment obstacles that already have parts too (their parts are replaced).
        #[arg(long)]
        replace: bool,
        /// RMS surface distance (m) a part may have from the scan; merges must fit within it.
        #[arg(long, default_value_t = 0.005)]
        tolerance: f64,
        /// How an obstacle is cut into pieces before fitting: `boxes` (its voxels covered
        /// by the largest boxes: members of boards, bars, tubes) or `vhacd` (convex pieces).
        #[arg(long, default_value = "boxes")]
        method: tapom::segment::Method,
        /// Most pieces one obstacle is cut into before merging.
        #[arg(long, default_value_t = 64)]
        max_pieces: u32,
        /// Voxels along an obstacle's longest side when cutting it.
        #[arg(long, default_value_t = 64)]
        resolution: u32,
        /// Concavity VHACD leaves in a piece (share of the size; `--method vhacd` only).
        #[arg(long, default_value_t = 0.002)]
        concavity: f64,
        /// Mesh components closer than this (m) are one obstacle (default: 3 tolerances).
        #[arg(long)]
        join: Option<f64>,
        /// One JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
        /// No progress lines on stderr.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Write a synthetic scan (OBJ) of a known structure: frame, shelf, scaffold or
    /// frame_pipe_ball, the welded surface of their primitives with noise and holes, to try
    /// `tapom segment` on a mesh whose answer is known.
    Scan {
        name: String,
        /// The OBJ file to write.
        #[arg(long)]
        out: PathBuf,
        /// Grid step of the surface (m), about the triangle size.
        #[arg(long, default_value_t = 0.005)]
        step: f64,
        /// Uniform noise on every vertex coordinate (m).
        #[arg(long, default_value_t = 0.002)]
        noise: f64,
        /// Round holes punched into the surface.
        #[arg(long, default_value_t = 0)]
        holes: usize,
        /// Their radius (m).
        #[arg(long, default_value_t = 0.02)]
        hole_radius: f64,
        /// Share of triangles dropped at random.
        #[arg(long, default_value_t = 0.0)]
        drop: f64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Inverse kinematics for a tip (or object) pose: every solution with its validity.
    Ik {
        scene: PathBuf,
        /// Position x y z (m) in the world.
        #[arg(long, num_args = 3, allow_negative_numbers = true, value_names = ["X", "Y", "Z"])]
        xyz: Vec<f64>,
        /// Orientation roll pitch yaw (rad), URDF convention.
        #[arg(long, num_args = 3, allow_negative_numbers = true, value_names = ["R", "P", "Y"], default_values_t = [0.0, 0.0, 0.0])]
        rpy: Vec<f64>,
        /// The pose is the object's frame, not the tip link's.
        #[arg(long)]
        object: bool,
        /// Seed of the numerical solver's random restarts.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// One JSON object instead of the list.
        #[arg(long)]
        json: bool,
    },
    /// Set up a new robot from its URDF: the chain, joint limits, IK solver and collision
    /// geometry, and the self-collision ignore file by MoveIt Setup Assistant's rules.
    Robot(robot::RobotArgs),
}

pub fn run() -> i32 {
    let cli = Cli::parse();
    let out = match cli.command {
        Command::Info { scene, json } => info::run(&scene, json),
        Command::Robot(args) => robot::run(&args),
        Command::Check {
            scene,
            trajectory,
            resolution,
            certified,
            any_endpoints,
            limit_tolerance,
            json,
        } => check::run(
            &scene,
            &trajectory,
            &check::Args {
                resolution,
                certified,
                any_endpoints,
                limit_tolerance,
                json,
            },
        ),
        Command::Topology {
            scene,
            json,
            seed,
            rrd,
            connect,
            params,
        } => topology::run(
            &scene,
            seed,
            &params,
            json,
            Sink::new(rrd.as_deref(), connect.as_deref()),
        ),
        Command::Plan {
            scene,
            planner,
            seed,
            out,
            joint_trajectory,
            rate,
            timing_path,
            json,
            no_smooth,
            motion,
            recheck,
            recheck_resolution,
            rrd,
            connect,
            params,
        } => plan::run(
            &scene,
            &plan::Args {
                planner: &planner,
                seed,
                out: out.as_deref(),
                joint_trajectory: joint_trajectory.as_deref(),
                rate,
                timing_path: timing_path.as_deref(),
                json,
                no_smooth,
                motion: &motion,
                recheck: &recheck,
                recheck_resolution,
                sink: Sink::new(rrd.as_deref(), connect.as_deref()),
                overrides: &params,
            },
        ),
        Command::Bench(args) => bench::run(&args),
        Command::Rrd { file, json } => rrd_contents(&file, json),
        Command::View { scene } => view::view(scene.as_deref()),
        Command::Render {
            scene,
            out,
            layers,
            size,
            camera,
            seed,
            at,
            segment,
        } => view::render(
            &scene,
            &view::RenderArgs {
                out: &out,
                layers: &layers,
                size: &size,
                camera: camera.as_deref(),
                seed,
                at,
                segment,
            },
        ),
        Command::Segment {
            scene,
            out,
            replace,
            tolerance,
            method,
            max_pieces,
            resolution,
            concavity,
            join,
            json,
            quiet,
        } => segment::run(
            &scene,
            &segment::Args {
                out: &out,
                replace,
                params: tapom::segment::SegmentParams {
                    tolerance,
                    method,
                    max_pieces,
                    resolution,
                    concavity,
                    join,
                },
                json,
                quiet,
            },
        ),
        Command::Scan {
            name,
            out,
            step,
            noise,
            holes,
            hole_radius,
            drop,
            seed,
        } => segment::scan(
            &name,
            &out,
            &tapom::segment::synth::ScanSpec {
                step,
                noise,
                holes: (holes, hole_radius),
                drop_share: drop,
                seed,
            },
        ),
        Command::Ik {
            scene,
            xyz,
            rpy,
            object,
            seed,
            json,
        } => ik::run(
            &scene,
            [xyz[0], xyz[1], xyz[2]],
            [rpy[0], rpy[1], rpy[2]],
            object,
            seed,
            json,
        ),
    };
    match out {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

/// `--motion certified|discrete`; a discrete check steps by `resolution` (the run's
/// `planner.motion_resolution`).
pub fn parse_motion(
    name: &str,
    resolution: f64,
) -> Result<tapom::collision::MotionCheck, tapom::Error> {
    match name {
        "certified" => Ok(tapom::collision::MotionCheck::CERTIFIED),
        "discrete" => Ok(tapom::collision::MotionCheck::Discrete { resolution }),
        other => Err(tapom::Error::field(
            std::path::Path::new("<command line>"),
            "--motion",
            other,
            "use \"certified\" or \"discrete\"",
        )),
    }
}

/// `--recheck NAME` with `--recheck-resolution`.
pub fn parse_recheck(
    name: &str,
    resolution: f64,
) -> Result<tapom::planning::Recheck, tapom::Error> {
    let cl = std::path::Path::new("<command line>");
    match name {
        "certified" => Ok(tapom::planning::Recheck::Certified),
        "dense" if resolution.is_finite() && resolution > 0.0 && resolution <= 0.1 => {
            Ok(tapom::planning::Recheck::Dense { resolution })
        }
        "dense" => Err(tapom::Error::field(
            cl,
            "--recheck-resolution",
            resolution,
            "must be a joint step in (0, 0.1] rad",
        )),
        other => Err(tapom::Error::field(
            cl,
            "--recheck",
            other,
            "use \"certified\" or \"dense\"",
        )),
    }
}

/// Why `--rrd`, `--connect` and `tapom rrd` are refused by a build without the recorder.
pub const NO_RERUN: &str =
    "this tapom was built without the `rerun` feature (build with default features)";

/// Where `rerun --serve`/a plain `rerun` viewer listens by default.
const DEFAULT_VIEWER: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Where a recording goes: `--rrd FILE` or `--connect [ADDR]` (clap makes them exclusive).
#[derive(Clone, Copy, Debug, Default)]
pub struct Sink<'a> {
    pub file: Option<&'a std::path::Path>,
    pub connect: Option<&'a str>,
}

impl<'a> Sink<'a> {
    pub fn new(file: Option<&'a std::path::Path>, connect: Option<&'a str>) -> Sink<'a> {
        Sink { file, connect }
    }

    fn flag(&self) -> (&'static str, String) {
        match (self.file, self.connect) {
            (Some(p), _) => ("--rrd", p.display().to_string()),
            (None, Some(a)) => ("--connect", a.to_string()),
            (None, None) => ("--rrd", String::new()),
        }
    }

    /// An input error about this sink.
    pub fn error(&self, reason: impl Into<String>) -> tapom::Error {
        let (flag, value) = self.flag();
        tapom::Error::field(std::path::Path::new("<command line>"), flag, value, reason)
    }
}

/// Opens a recorder when `--rrd` or `--connect` was given; an input error when the build has
/// no recorder.
#[cfg(feature = "rerun")]
pub fn recorder(
    scene: &tapom::Scene,
    sink: Sink,
) -> Result<Option<tapom::record::Recorder>, tapom::Error> {
    let r = match (sink.file, sink.connect) {
        (Some(p), _) => tapom::record::Recorder::to_file(scene, p),
        (None, Some(a)) => tapom::record::Recorder::connect(scene, a),
        (None, None) => return Ok(None),
    };
    r.map(Some).map_err(|e| sink.error(e))
}

#[cfg(not(feature = "rerun"))]
pub fn recorder(
    _scene: &tapom::Scene,
    sink: Sink,
) -> Result<Option<tapom::events::NullObserver>, tapom::Error> {
    if sink.file.is_none() && sink.connect.is_none() {
        return Ok(None);
    }
    Err(sink.error(NO_RERUN))
}

#[cfg(feature = "rerun")]
fn rrd_contents(file: &std::path::Path, json: bool) -> Result<i32, tapom::Error> {
    let c = tapom::record::Contents::read(file).map_err(|e| tapom::Error::Syntax {
        path: file.to_path_buf(),
        message: e,
    })?;
    if json {
        println!("{}", serde_json::to_string_pretty(&c).unwrap_or_default());
    } else {
        for (path, rows) in &c.rows {
            println!("{rows:6}  {path}");
        }
        println!(
            "{} entity paths; blueprint: {}",
            c.rows.len(),
            if c.blueprint.is_empty() {
                "none".to_string()
            } else {
                format!("{} entities", c.blueprint.len())
            }
        );
    }
    Ok(0)
}

#[cfg(not(feature = "rerun"))]
fn rrd_contents(file: &std::path::Path, _json: bool) -> Result<i32, tapom::Error> {
    Err(Sink::new(Some(file), None).error(NO_RERUN))
}

/// `[x, y, z]` and `[roll, pitch, yaw]` of a pose, for printing.
pub fn xyz_rpy(p: &tapom::math::Pose) -> ([f64; 3], [f64; 3]) {
    let t = p.translation.vector;
    let (r, pi, y) = p.rotation.euler_angles();
    ([t.x, t.y, t.z], [r, pi, y])
}

pub fn fmt3(v: [f64; 3]) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2])
}
