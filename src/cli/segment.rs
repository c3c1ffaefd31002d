//! `tapom segment`: propose boxes, cylinders and spheres for the scene's mesh obstacles and
//! write the scene with them. The output keeps the input's text and comments (the same
//! rewrite as the app's save); relative paths are rebased when it goes to another folder.

use std::path::{Path, PathBuf};
use tapom::events::{Event, Observer};
use tapom::scene::edit::{rewrite, write_atomically};
use tapom::segment::{scene::fill, SegmentParams};
use tapom::{Error, Scene};

pub struct Args<'a> {
    pub out: &'a Path,
    pub replace: bool,
    pub params: SegmentParams,
    pub json: bool,
    pub quiet: bool,
}

/// Prints each stage as it ends (stderr), so a long scan shows progress.
struct Progress {
    quiet: bool,
}

impl Observer for Progress {
    fn event(&mut self, e: &Event) {
        if self.quiet {
            return;
        }
        match e {
            Event::StageFinished { stage, seconds } => {
                eprintln!("  {stage}: {:.3} s", seconds)
            }
            Event::Message { text } => eprintln!("  {text}"),
            _ => {}
        }
    }
}

pub fn run(scene_path: &Path, args: &Args) -> Result<i32, Error> {
    args.params.validate().map_err(|e| {
        // the message starts with the parameter's name: name the flag the user typed
        let name = e.split_whitespace().next().unwrap_or("").replace('_', "-");
        let value = match name.as_str() {
            "tolerance" => args.params.tolerance.to_string(),
            "max-pieces" => args.params.max_pieces.to_string(),
            "resolution" => args.params.resolution.to_string(),
            "concavity" => args.params.concavity.to_string(),
            _ => format!("{:?}", args.params.join),
        };
        Error::field(Path::new("<command line>"), format!("--{name}"), value, e)
    })?;
    // the scene must load as it is (a mesh obstacle without parts is fine)
    let scene = Scene::load(scene_path)?;
    let text = std::fs::read_to_string(scene_path)
        .map_err(|e| Error::io(scene_path, "cannot read scene", e))?;
    let t = std::time::Instant::now();
    let mut progress = Progress {
        quiet: args.quiet || args.json,
    };
    let (obstacles, reports) = fill(
        &scene.file.obstacles,
        scene_path,
        &args.params,
        args.replace,
        &mut progress,
    )?;
    if reports.is_empty() {
        return Err(Error::field(
            scene_path,
            "obstacles",
            scene.file.obstacles.len(),
            if args.replace {
                "no obstacle has a mesh to segment"
            } else {
                "no obstacle has a mesh and no parts (use --replace to segment again)"
            },
        ));
    }
    let mut out_text = rewrite(scene_path, &text, &[], &obstacles, &scene.file.query)?;
    out_text = rebase_paths(&out_text, scene_path, args.out)?;
    write_atomically(args.out, &out_text)?;
    // what was written must load (it is the next command's input)
    let written = Scene::load(args.out)?;
    let secs = t.elapsed().as_secs_f64();

    if args.json {
        let v = serde_json::json!({
            "scene": scene.name,
            "out": args.out,
            "time_s": secs,
            "obstacles": reports.iter().map(|r| serde_json::json!({
                "name": r.name,
                "mesh": r.mesh,
                "triangles": r.segmentation.triangles,
                "time_s": r.segmentation.seconds,
                "written_as": r.written_as,
                "found": r.segmentation.obstacles.iter().map(|o| serde_json::json!({
                    "pieces": o.pieces,
                    "triangles": o.triangles,
                    "parts": o.parts.iter().map(|p| serde_json::json!({
                        "name": p.spec.name,
                        "shape": p.spec.shape,
                        "size": p.spec.size,
                        "radius": p.spec.radius,
                        "length": p.spec.length,
                        "xyz": p.spec.xyz,
                        "rpy": p.spec.rpy,
                        "rms": p.fit.rms,
                        "q90": p.fit.q90,
                        "max": p.fit.max,
                        "area": p.area,
                    })).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        return Ok(0);
    }
    for r in &reports {
        println!(
            "{} ({}): {} triangles, {} obstacle(s) in {:.3} s",
            r.name,
            r.mesh.display(),
            r.segmentation.triangles,
            r.segmentation.obstacles.len(),
            r.segmentation.seconds
        );
        for (o, name) in r.segmentation.obstacles.iter().zip(&r.written_as) {
            println!(
                "  {name}: {} part(s) from {} piece(s), {} triangles",
                o.parts.len(),
                o.pieces,
                o.triangles
            );
            for p in &o.parts {
                println!(
                    "    {:<12} {:<8} {:<32} fit rms {:5.1} mm  90 % within {:5.1} mm  max {:5.1} mm",
                    p.spec.name.as_deref().unwrap_or("?"),
                    p.spec.shape,
                    dims(&p.spec),
                    p.fit.rms * 1e3,
                    p.fit.q90 * 1e3,
                    p.fit.max * 1e3
                );
            }
        }
    }
    println!(
        "wrote {} ({} obstacles, {} parts) in {:.3} s",
        args.out.display(),
        written.obstacles.len(),
        written.parts.len(),
        secs
    );
    Ok(0)
}

fn dims(p: &tapom::scene::file::PartSpec) -> String {
    match (p.size, p.radius, p.length) {
        (Some(s), _, _) => format!("{:.3} x {:.3} x {:.3}", s[0], s[1], s[2]),
        (None, Some(r), Some(l)) => format!("r {r:.3} l {l:.3}"),
        (None, Some(r), None) => format!("r {r:.3}"),
        _ => String::new(),
    }
}

/// The scene text with its relative paths (`robot.urdf`, `robot.ignore_file`,
/// `obstacles[].mesh`) made relative to `out`'s folder instead of `from`'s.
fn rebase_paths(text: &str, from: &Path, out: &Path) -> Result<String, Error> {
    let abs = |p: &Path| -> PathBuf {
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        normalize(&p)
    };
    let from_dir = abs(from.parent().unwrap_or(Path::new(".")));
    let out_dir = abs(out.parent().unwrap_or(Path::new(".")));
    if from_dir == out_dir {
        return Ok(text.to_string());
    }
    let mut doc: toml_edit::DocumentMut =
        text.parse()
            .map_err(|e: toml_edit::TomlError| Error::Syntax {
                path: from.to_path_buf(),
                message: e.to_string(),
            })?;
    let fix = |item: &mut toml_edit::Item| {
        if let Some(s) = item.as_str() {
            let p = Path::new(s);
            // a `package://` URL is found the same way from any folder
            if p.is_relative() && !s.contains("://") {
                let target = normalize(&from_dir.join(p));
                let rel = relative(&target, &out_dir);
                let decor = item.as_value().map(|v| v.decor().clone());
                *item = toml_edit::value(rel.to_string_lossy().to_string());
                if let (Some(d), Some(v)) = (decor, item.as_value_mut()) {
                    *v.decor_mut() = d;
                }
            }
        }
    };
    if let Some(robot) = doc.get_mut("robot").and_then(|r| r.as_table_like_mut()) {
        for key in ["urdf", "ignore_file", "srdf"] {
            if let Some(item) = robot.get_mut(key) {
                fix(item);
            }
        }
    }
    if let Some(obstacles) = doc
        .get_mut("obstacles")
        .and_then(|o| o.as_array_of_tables_mut())
    {
        for t in obstacles.iter_mut() {
            if let Some(item) = t.get_mut("mesh") {
                fix(item);
            }
        }
    }
    Ok(doc.to_string())
}

/// `a/b/../c` -> `a/c` without touching the file system.
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            std::path::Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// `target` relative to the folder `base` (both absolute and normalised).
fn relative(target: &Path, base: &Path) -> PathBuf {
    let t: Vec<_> = target.components().collect();
    let b: Vec<_> = base.components().collect();
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

/// `tapom scan`: a synthetic scan of a named structure.
pub fn scan(name: &str, out: &Path, spec: &tapom::segment::synth::ScanSpec) -> Result<i32, Error> {
    let cli = Path::new("<command line>");
    let Some(solids) = tapom::segment::synth::named(name) else {
        return Err(Error::field(
            cli,
            "NAME",
            name,
            "one of frame, shelf, scaffold, frame_pipe_ball",
        ));
    };
    if !(spec.step.is_finite() && spec.step >= 5e-4) {
        return Err(Error::field(
            cli,
            "--step",
            spec.step,
            "must be at least 0.0005 m",
        ));
    }
    for (flag, v) in [("--noise", spec.noise), ("--hole-radius", spec.holes.1)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::field(cli, flag, v, "must be a length >= 0"));
        }
    }
    if !(0.0..1.0).contains(&spec.drop_share) {
        return Err(Error::field(
            cli,
            "--drop",
            spec.drop_share,
            "must be in [0, 1)",
        ));
    }
    let mesh = tapom::segment::synth::scan(&solids, spec);
    let comment = format!(
        "synthetic scan of `{name}` (tapom scan): step {} m, noise {} m, {} holes of {} m, {} dropped, seed {}",
        spec.step, spec.noise, spec.holes.0, spec.holes.1, spec.drop_share, spec.seed
    );
    tapom::segment::synth::write_obj(&mesh, out, &comment)
        .map_err(|e| Error::io(out, "cannot write the scan", e))?;
    println!(
        "wrote {} ({} triangles, {} vertices)",
        out.display(),
        mesh.indices.len() / 3,
        mesh.positions.len()
    );
    Ok(0)
}
