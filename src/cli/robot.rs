//! `tapom robot URDF --tip LINK`: what a new robot looks like to tapom (chain, limits, IK
//! solver, collision geometry) and its self-collision ignore file by MoveIt Setup
//! Assistant's rules, written next to the URDF where scenes find it by default.

use serde_json::json;
use std::path::{Path, PathBuf};
use tapom::collision::matrix::{self, Reason};
use tapom::robot::{IkSolver, JointKind, Robot};
use tapom::scene::ignore;
use tapom::Error;

#[derive(clap::Args)]
pub struct RobotArgs {
    /// The robot's URDF.
    pub urdf: PathBuf,
    /// Link that holds the object: the end of the planned chain.
    #[arg(long)]
    pub tip: String,
    /// IK solver to try: "auto", "numeric" or a closed-form preset name.
    #[arg(long, default_value = "auto")]
    pub ik: String,
    /// Random configurations sampled for the "always" and "never" rules (MoveIt's default
    /// sampling density is 10 000).
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    /// Seed of the sampled configurations.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where to write the ignore file (default: `<urdf stem>.ignore.toml` next to the URDF,
    /// which scenes read by default).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the disabled pairs as an SRDF (`disable_collisions`), for MoveIt.
    #[arg(long)]
    pub srdf: Option<PathBuf>,
    /// Replace an existing ignore file or SRDF.
    #[arg(long)]
    pub force: bool,
    /// Cut this link's single concave collision mesh into convex pieces (VHACD, cached next
    /// to the mesh); repeat for more links, or `*` for every link.
    #[arg(long, value_name = "LINK")]
    pub decompose: Vec<String>,
    /// Most vertices a collision hull keeps (bigger hulls become a containing polytope).
    #[arg(long, default_value_t = tapom::robot::hulls::MAX_HULL_VERTICES)]
    pub max_hull_vertices: usize,
    /// Hold a movable joint at a value (JOINT=VALUE, repeatable), as a scene's
    /// `robot.locked_joints` does: a gripper's fingers that branch off the arm.
    #[arg(long, value_name = "JOINT=VALUE")]
    pub lock: Vec<String>,
    /// Print the report only; write no file.
    #[arg(long)]
    pub dry_run: bool,
    /// One JSON object instead of the readable report.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &RobotArgs) -> Result<i32, Error> {
    let cli = Path::new("<command line>");
    if args.samples == 0 {
        return Err(Error::field(
            cli,
            "--samples",
            args.samples,
            "must be at least 1: the always/never rules need samples",
        ));
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.urdf.with_extension("ignore.toml"));
    // refuse before the work, so nothing computed is lost to a refusal
    if !args.dry_run && !args.force {
        for (flag, p) in [("--out", Some(&out)), ("--srdf", args.srdf.as_ref())] {
            if let Some(p) = p.filter(|p| p.exists()) {
                return Err(Error::field(
                    cli,
                    flag,
                    p.display().to_string(),
                    "the file exists; pass --force to replace it, or write elsewhere",
                ));
            }
        }
    }
    if args.max_hull_vertices < 8 {
        return Err(Error::field(
            cli,
            "--max-hull-vertices",
            args.max_hull_vertices,
            "must be at least 8 (the box of the axis planes)",
        ));
    }
    let opts = tapom::robot::MeshOptions {
        decompose: args.decompose.clone(),
        max_hull_vertices: args.max_hull_vertices,
    };
    let mut locked = Vec::new();
    for (i, l) in args.lock.iter().enumerate() {
        let v = l
            .split_once('=')
            .and_then(|(n, v)| Some((n.trim().to_string(), v.trim().parse::<f64>().ok()?)));
        let Some(v) = v else {
            return Err(Error::field(
                cli,
                format!("--lock[{i}]"),
                l,
                "must be JOINT=VALUE, e.g. panda_finger_joint1=0.02",
            ));
        };
        locked.push(v);
    }
    let robot = Robot::from_urdf_with(&args.urdf, &args.tip, &opts, &locked)?;
    for (i, l) in args.decompose.iter().enumerate() {
        if l != "*" && robot.link_index(l).is_none() {
            return Err(Error::field(
                cli,
                format!("--decompose[{i}]"),
                l,
                format!("no such link on the chain of {}", args.urdf.display()),
            ));
        }
    }
    let ik = IkSolver::new(&robot, &args.ik).map_err(|r| Error::field(cli, "--ik", &args.ik, r))?;
    let m = matrix::compute(&robot, args.samples, args.seed);

    if !args.dry_run {
        let header = format!(
            "Self-collision pairs tapom skips for {} ({}), written by\n`tapom robot {} --tip {} --samples {} --seed {}`.",
            robot.name,
            args.urdf.display(),
            args.urdf.display(),
            args.tip,
            args.samples,
            args.seed
        );
        write(&out, &ignore::ignore_file_text(&m, &header))?;
        if let Some(p) = &args.srdf {
            write(p, &ignore::srdf_text(&m, &robot.name))?;
        }
    }

    let root = robot
        .links
        .first()
        .map(|l| l.name.clone())
        .unwrap_or_default();
    let joints: Vec<_> = robot
        .joints
        .iter()
        .map(|j| {
            json!({
                "name": j.name,
                "kind": format!("{:?}", j.kind).to_lowercase(),
                "parent": robot.links[j.parent].name,
                "child": robot.links[j.child].name,
                "lower": (j.kind != JointKind::Fixed).then_some(j.limits.0),
                "upper": (j.kind != JointKind::Fixed).then_some(j.limits.1),
                "velocity": (j.kind != JointKind::Fixed).then_some(j.velocity),
                "acceleration": j.acceleration,
            })
        })
        .collect();
    let links: Vec<_> = robot
        .links
        .iter()
        .filter(|l| !l.collision.is_empty())
        .map(|l| {
            let (kinds, hull_vertices) = shape_summary(l);
            let meshes: Vec<_> = l.meshes.iter().map(|m| json!(m)).collect();
            json!({
                "name": l.name,
                "shapes": kinds.iter().map(|(k, n)| json!({"kind": k, "count": n})).collect::<Vec<_>>(),
                "hull_vertices": hull_vertices,
                "meshes": meshes,
            })
        })
        .collect();
    let written = (!args.dry_run).then(|| out.clone());
    if args.json {
        let v = json!({
            "robot": robot.name, "urdf": args.urdf, "root": root, "tip": args.tip,
            "dof": robot.dof(), "joints": joints, "ik": ik.name(),
            "links_with_geometry": links,
            "links_without_geometry": robot.links.iter().filter(|l| l.collision.is_empty()).map(|l| &l.name).collect::<Vec<_>>(),
            "self_collision": m,
            "visual": tapom::robot::visual::VisualSummary::of(&robot.links),
            "ignore_file": written, "srdf": args.srdf.as_ref().filter(|_| !args.dry_run),
        });
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        return Ok(0);
    }

    println!(
        "robot {} ({}): {} joints from {root} to {}",
        robot.name,
        args.urdf.display(),
        robot.dof(),
        args.tip
    );
    println!("chain (root first):");
    for j in &robot.joints {
        let (p, c) = (&robot.links[j.parent].name, &robot.links[j.child].name);
        if j.kind == JointKind::Fixed {
            println!("  {:<24} fixed       {p} -> {c}", j.name);
            continue;
        }
        let unit = if j.kind == JointKind::Prismatic {
            "m"
        } else {
            "rad"
        };
        let acc = j
            .acceleration
            .map(|a| format!(", acc {a:.3} {unit}/s^2"))
            .unwrap_or_default();
        let range = if j.kind == JointKind::Continuous {
            "continuous".to_string()
        } else {
            format!("[{:.4}, {:.4}] {unit}", j.limits.0, j.limits.1)
        };
        println!(
            "  {:<24} {:<11} {range}, vel {:.3} {unit}/s{acc}   {p} -> {c}",
            j.name,
            format!("{:?}", j.kind).to_lowercase(),
            j.velocity
        );
    }
    println!("IK: {}", ik.name());
    println!(
        "collision geometry: {} links with geometry",
        robot
            .links
            .iter()
            .filter(|l| !l.collision.is_empty())
            .count()
    );
    for l in robot.links.iter().filter(|l| !l.collision.is_empty()) {
        let (kinds, verts) = shape_summary(l);
        let shapes: Vec<String> = kinds.iter().map(|(k, n)| format!("{n} {k}")).collect();
        let verts = if verts > 0 {
            format!(" ({verts} hull vertices)")
        } else {
            String::new()
        };
        println!("  {:<24} {}{verts}", l.name, shapes.join(", "));
        for m in &l.meshes {
            println!("  {:<24}   {}", "", m.summary());
        }
    }
    let bare: Vec<&str> = robot
        .links
        .iter()
        .filter(|l| l.collision.is_empty())
        .map(|l| l.name.as_str())
        .collect();
    if !bare.is_empty() {
        println!("  no geometry: {}", bare.join(", "));
    }
    println!(
        "look (drawn only): {}",
        tapom::robot::visual::VisualSummary::of(&robot.links).line()
    );
    let proven = m
        .pairs
        .iter()
        .filter(|p| p.reason == Some(Reason::Never) && p.proven)
        .count();
    println!(
        "self-collision, MoveIt Setup Assistant's rules over {} random configurations (seed {}):",
        m.samples, m.seed
    );
    println!(
        "  {} pairs: {} adjacent, {} default, {} always, {} never ({proven} proven over the joint limits), {} checked",
        m.pairs.len(),
        m.count(Reason::Adjacent),
        m.count(Reason::Default),
        m.count(Reason::Always),
        m.count(Reason::Never),
        m.pairs.iter().filter(|p| p.reason.is_none()).count()
    );
    for p in &m.pairs {
        let what = match p.reason {
            None => format!(
                "checked (collides in {:.1} % of samples)",
                100.0 * p.collisions as f64 / m.samples as f64
            ),
            Some(Reason::Never) if p.proven => "never (proven)".into(),
            Some(r) => r.as_str().into(),
        };
        println!("    {:<24} {:<24} {what}", p.link1, p.link2);
    }
    match written {
        Some(p) => {
            println!(
                "wrote {} ({} disabled pairs)",
                p.display(),
                m.disabled().count()
            );
            if let Some(s) = &args.srdf {
                println!("wrote {}", s.display());
            }
        }
        None => println!("dry run: no file written"),
    }
    Ok(0)
}

/// A link's collision shapes counted by kind, and the vertices of its hulls.
fn shape_summary(l: &tapom::robot::Link) -> (Vec<(&'static str, usize)>, usize) {
    let mut kinds: Vec<(&'static str, usize)> = Vec::new();
    let mut hull_vertices = 0;
    for (_, p) in &l.collision {
        match kinds.iter_mut().find(|(k, _)| *k == p.kind()) {
            Some((_, n)) => *n += 1,
            None => kinds.push((p.kind(), 1)),
        }
        if let tapom::geometry::Primitive::ConvexHull { points } = p {
            hull_vertices += points.len();
        }
    }
    (kinds, hull_vertices)
}

/// Writes through a temporary file, so an interrupted run leaves the old file whole.
fn write(p: &Path, text: &str) -> Result<(), Error> {
    let tmp = p.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, "cannot write", e))?;
    std::fs::rename(&tmp, p).map_err(|e| Error::io(p, "cannot write", e))
}
