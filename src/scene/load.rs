//! Reading a scene file and checking every value before anything uses it. Each error names
//! the file, the field (as a TOML path like `obstacles[0].parts[2].size`) and the value.

use super::file::{ObjectSpec, PartSpec, PoseSpec, SceneFile, FORMAT_VERSION};
use super::{Object, Obstacle, Part, Scene};
use crate::error::{Error, Result};
use crate::geometry::Primitive;
use crate::math::{pose, Pose};
use crate::robot::{IkSolver, Robot};
use std::path::{Path, PathBuf};

impl Scene {
    /// Reads and validates a scene file. Paths inside it are relative to its folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|e| Error::io(path, "cannot read scene", e))?;
        let file: SceneFile = toml::from_str(&text).map_err(|e| Error::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        Scene::from_file(path, file)
    }

    /// Validates an already parsed scene file; `path` locates relative paths and names errors.
    pub fn from_file(path: &Path, file: SceneFile) -> Result<Scene> {
        if file.version != FORMAT_VERSION {
            return Err(Error::field(
                path,
                "version",
                file.version,
                format!("this tapom reads scene format version {FORMAT_VERSION}"),
            ));
        }
        if file.name.trim().is_empty() {
            return Err(Error::field(path, "name", &file.name, "must not be empty"));
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        let base = pose_of(path, "robot.base", &file.robot.base)?;
        let urdf = urdf_of(path, dir, &file.robot.urdf)?;
        let locked: Vec<(String, f64)> = file
            .robot
            .locked_joints
            .iter()
            .map(|(k, v)| (k.clone(), *v))
            .collect();
        let mesh_opts = mesh_options_of(path, &file.robot)?;
        let robot = Robot::from_urdf_with(&urdf, &file.robot.tip, &mesh_opts, &locked).map_err(
            |e| match e {
                Error::Urdf { reason, .. } if reason.starts_with("unknown tip link") => {
                    Error::field(path, "robot.tip", &file.robot.tip, reason)
                }
                Error::Urdf { reason, .. } if reason.starts_with("locked joint") => {
                    // the joint's name is the second word in quotes: name that entry
                    let name = reason.split('"').nth(1).unwrap_or_default().to_string();
                    let v = file
                        .robot
                        .locked_joints
                        .get(&name)
                        .copied()
                        .unwrap_or(f64::NAN);
                    Error::field(path, format!("robot.locked_joints.{name}"), v, reason)
                }
                other => other,
            },
        )?;
        let ik = IkSolver::new(&robot, &file.robot.ik)
            .map_err(|r| Error::field(path, "robot.ik", &file.robot.ik, r))?;
        let link = |field: String, name: &str| -> Result<usize> {
            robot.link_index(name).ok_or_else(|| {
                Error::field(
                    path,
                    field,
                    name,
                    format!("no such link in {}", urdf.display()),
                )
            })
        };
        let mut ignore_pairs = Vec::new();
        for (i, [a, b]) in file.robot.ignore_pairs.iter().enumerate() {
            ignore_pairs.push((
                link(format!("robot.ignore_pairs[{i}]"), a)?,
                link(format!("robot.ignore_pairs[{i}]"), b)?,
            ));
        }
        let ignore_file = match &file.robot.ignore_file {
            Some(f) => {
                let p = dir.join(f);
                if !p.exists() {
                    return Err(Error::field(
                        path,
                        "robot.ignore_file",
                        f,
                        format!("file {} does not exist", p.display()),
                    ));
                }
                Some(p)
            }
            None => {
                let p = urdf.with_extension("ignore.toml");
                p.exists().then_some(p)
            }
        };
        let mut disabled = Vec::new();
        if let Some(p) = ignore_file {
            disabled.push((p.clone(), super::ignore::read_ignore_file(&p)?));
        }
        if let Some(f) = &file.robot.srdf {
            let p = dir.join(f);
            if !p.exists() {
                return Err(Error::field(
                    path,
                    "robot.srdf",
                    f,
                    format!("file {} does not exist", p.display()),
                ));
            }
            disabled.push((p.clone(), super::ignore::read_srdf(&p)?));
        }
        for (p, pairs) in disabled {
            for d in pairs {
                let index = |name: &str, which: &str| -> Result<Option<usize>> {
                    match robot.link_index(name) {
                        Some(i) => Ok(Some(i)),
                        // a link of the URDF off the planned chain: nothing to skip
                        None if robot.urdf_links.iter().any(|l| l == name) => Ok(None),
                        None => Err(Error::field(
                            &p,
                            format!("{}.{which}", d.field),
                            name,
                            format!("no such link in {}", urdf.display()),
                        )),
                    }
                };
                let (a, b) = (index(&d.link1, "link1")?, index(&d.link2, "link2")?);
                if let (Some(a), Some(b)) = (a, b) {
                    ignore_pairs.push((a, b));
                }
            }
        }
        for (i, n) in file.robot.decompose.iter().enumerate() {
            if n != "*" {
                link(format!("robot.decompose[{i}]"), n)?;
            }
        }
        let mut object_ignore = Vec::new();
        for (i, n) in file.robot.object_ignore.iter().enumerate() {
            object_ignore.push(link(format!("robot.object_ignore[{i}]"), n)?);
        }
        let object = object_of(path, &file.object)?;
        let (obstacles, parts) = obstacles_of(path, dir, &file.obstacles, &[])?;
        query_of(path, &robot, &file.query)?;
        file.planner
            .validate()
            .map_err(|(k, v, r)| Error::field(path, format!("planner.{k}"), v, r))?;
        Ok(Scene {
            name: file.name.clone(),
            path: path.to_path_buf(),
            start: file.query.start.clone(),
            goal: file.query.goal.clone(),
            params: file.planner.clone(),
            file,
            robot,
            ik,
            base,
            object,
            obstacles,
            parts,
            ignore_pairs,
            object_ignore,
        })
    }

    /// The same scene with other obstacles and query: what the editor calls after every edit.
    /// The robot and object are kept (no URDF or mesh re-read), so it is cheap enough to run
    /// on each drag; the new obstacles and query are validated as `load` would.
    pub fn with_obstacles(
        &self,
        obstacles: &[super::file::ObstacleSpec],
        query: &super::file::QuerySpec,
    ) -> Result<Scene> {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        // meshes this scene already read are not parsed again on every edit (a drag edits
        // each frame, and a scan can be large)
        let known: Vec<PathBuf> = self
            .obstacles
            .iter()
            .filter_map(|o| o.mesh.clone())
            .collect();
        let (obs, parts) = obstacles_of(&self.path, dir, obstacles, &known)?;
        let mut file = self.file.clone();
        file.obstacles = obstacles.to_vec();
        file.query = query.clone();
        query_of(&self.path, &self.robot, &file.query)?;
        Ok(Scene {
            obstacles: obs,
            parts,
            start: file.query.start.clone(),
            goal: file.query.goal.clone(),
            file,
            ..self.clone()
        })
    }

    /// Start and goal against limits and collisions: the first problem, as an error naming
    /// the field, the value and the colliding pair.
    pub fn validate_query(&self, checker: &crate::collision::Checker) -> Result<()> {
        for (field, q) in [("query.start", &self.start), ("query.goal", &self.goal)] {
            let st = checker.check_state(q);
            if !st.is_valid() {
                return Err(Error::field(&self.path, field, q, st.to_string()));
            }
        }
        Ok(())
    }
}

/// The scene's `robot.urdf`: a path relative to the scene's folder, or a `package://` URL
/// resolved like a URDF's meshes (ROS_PACKAGE_PATH, then the scene's parent folders).
fn urdf_of(path: &Path, dir: &Path, urdf: &Path) -> Result<PathBuf> {
    let text = urdf.to_string_lossy();
    if text.starts_with("package://") || text.starts_with("file://") {
        return crate::robot::model::resolve_resource(dir, &text).ok_or_else(|| {
            let rpp = std::env::var("ROS_PACKAGE_PATH").unwrap_or_default();
            Error::field(
                path,
                "robot.urdf",
                &text,
                format!(
                    "not found in ROS_PACKAGE_PATH ({}) nor the scene's parent folders; for example-robot-data set ROS_PACKAGE_PATH to its cmeel.prefix/share folder",
                    if rpp.is_empty() { "unset".to_string() } else { rpp }
                ),
            )
        });
    }
    let p = dir.join(urdf);
    if !p.exists() {
        return Err(Error::field(
            path,
            "robot.urdf",
            urdf,
            format!("file {} does not exist", p.display()),
        ));
    }
    if !p.is_file() {
        // found by fuzzing: a folder here used to give an I/O error that named only the folder
        return Err(Error::field(
            path,
            "robot.urdf",
            urdf,
            format!("{} is not a file", p.display()),
        ));
    }
    Ok(p)
}

/// Start and goal: one finite value per actuated joint (limits and collisions come later,
/// in `validate_query`, because they need the checker).
fn query_of(path: &Path, robot: &Robot, query: &super::file::QuerySpec) -> Result<()> {
    let dof = robot.dof();
    for (field, q) in [("query.start", &query.start), ("query.goal", &query.goal)] {
        if q.len() != dof {
            return Err(Error::field(
                path,
                field,
                q,
                format!(
                    "needs {dof} values, one per actuated joint ({})",
                    robot.joint_names().join(", ")
                ),
            ));
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(Error::field(
                path,
                format!("{field}[{i}]"),
                q[i],
                "must be a finite number",
            ));
        }
    }
    Ok(())
}

/// Validates the obstacles of a scene file: names, meshes (relative to `dir`) and every part.
/// Meshes in `known` (resolved paths) were read before and are only checked to exist.
fn obstacles_of(
    path: &Path,
    dir: &Path,
    specs: &[super::file::ObstacleSpec],
    known: &[PathBuf],
) -> Result<(Vec<Obstacle>, Vec<Part>)> {
    let mut obstacles = Vec::new();
    let mut parts = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (oi, o) in specs.iter().enumerate() {
        if o.name.trim().is_empty() || o.name.contains('/') {
            return Err(Error::field(
                path,
                format!("obstacles[{oi}].name"),
                &o.name,
                "must be non-empty and contain no '/'",
            ));
        }
        if !seen.insert(o.name.clone()) {
            return Err(Error::field(
                path,
                format!("obstacles[{oi}].name"),
                &o.name,
                "two obstacles share this name",
            ));
        }
        let mesh = match &o.mesh {
            Some(m) => {
                let p = dir.join(m);
                if !p.exists() {
                    return Err(Error::field(
                        path,
                        format!("obstacles[{oi}].mesh"),
                        m,
                        format!("file {} does not exist", p.display()),
                    ));
                }
                if !known.contains(&p) {
                    if let Err(e) = crate::mesh::load_points(&p) {
                        return Err(Error::field(path, format!("obstacles[{oi}].mesh"), m, e));
                    }
                }
                Some(p)
            }
            None => None,
        };
        if o.parts.is_empty() && mesh.is_none() {
            return Err(Error::field(
                path,
                format!("obstacles[{oi}].parts"),
                "[]",
                "an obstacle needs parts (or a mesh to segment in the viewer)",
            ));
        }
        let mut idx = Vec::new();
        let mut part_names = std::collections::HashSet::new();
        for (pi, p) in o.parts.iter().enumerate() {
            let field = format!("obstacles[{oi}].parts[{pi}]");
            let label = p.name.clone().unwrap_or_else(|| pi.to_string());
            if label.trim().is_empty() || label.contains('/') {
                return Err(Error::field(
                    path,
                    format!("{field}.name"),
                    &label,
                    "must be non-empty and contain no '/'",
                ));
            }
            if !part_names.insert(label.clone()) {
                return Err(Error::field(
                    path,
                    format!("{field}.name"),
                    &label,
                    format!("two parts of obstacle {:?} share this name", o.name),
                ));
            }
            let (primitive, pose) = placed_part(path, &field, p)?;
            idx.push(parts.len());
            parts.push(Part {
                name: format!("{}/{}", o.name, label),
                obstacle: oi,
                primitive,
                pose,
            });
        }
        obstacles.push(Obstacle {
            name: o.name.clone(),
            mesh,
            parts: idx,
        });
    }
    Ok((obstacles, parts))
}

/// A part's shape and world pose, checked as the loader checks the part at `field`. The
/// editor uses it for parts that are not in the scene yet (segmentation proposals), so they
/// are drawn and refused by the same rules as the file's own parts.
pub fn placed_part(path: &Path, field: &str, p: &PartSpec) -> Result<(Primitive, Pose)> {
    let primitive = part_primitive(path, field, p)?;
    let pose = pose_of(
        path,
        field,
        &PoseSpec {
            xyz: p.xyz,
            rpy: p.rpy,
        },
    )?;
    Ok((primitive, pose))
}

/// How the robot's collision meshes are treated (`robot.decompose`, `robot.max_hull_vertices`).
fn mesh_options_of(path: &Path, r: &super::file::RobotSpec) -> Result<crate::robot::MeshOptions> {
    let mut o = crate::robot::MeshOptions {
        decompose: r.decompose.clone(),
        ..Default::default()
    };
    if let Some(n) = r.max_hull_vertices {
        if !(8..=100_000).contains(&n) {
            return Err(Error::field(
                path,
                "robot.max_hull_vertices",
                n,
                "must be within [8, 100000] (8: the box of the axis planes)",
            ));
        }
        o.max_hull_vertices = n;
    }
    Ok(o)
}

/// Largest length or coordinate a scene may hold (metres); angles are bounded by the same
/// number of radians. Far beyond any workcell, and well inside what the f32 fast checker and
/// parry's GJK/EPA handle: a 1e30 m box passed the old checks and made parry's EPA panic.
pub const MAX_EXTENT: f64 = 1e4;
/// Smallest length of a primitive (metres): below it parry's tolerances exceed the shape.
pub const MIN_LENGTH: f64 = 1e-6;

fn finite3(path: &Path, field: &str, v: [f64; 3]) -> Result<()> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::field(
            path,
            format!("{field}[{i}]"),
            v[i],
            "must be a finite number",
        ));
    }
    if let Some(i) = v.iter().position(|x| x.abs() > MAX_EXTENT) {
        return Err(Error::field(
            path,
            format!("{field}[{i}]"),
            v[i],
            format!("must be within [-{MAX_EXTENT:e}, {MAX_EXTENT:e}]"),
        ));
    }
    Ok(())
}

/// A length of a primitive: finite, and within [MIN_LENGTH, MAX_EXTENT].
fn length_ok(path: &Path, field: String, x: f64) -> Result<f64> {
    if !x.is_finite() || x <= 0.0 {
        return Err(Error::field(path, field, x, "must be a finite number > 0"));
    }
    if !(MIN_LENGTH..=MAX_EXTENT).contains(&x) {
        return Err(Error::field(
            path,
            field,
            x,
            format!("must be within [{MIN_LENGTH:e}, {MAX_EXTENT:e}] m"),
        ));
    }
    Ok(x)
}

fn pose_of(path: &Path, field: &str, p: &PoseSpec) -> Result<Pose> {
    finite3(path, &format!("{field}.xyz"), p.xyz)?;
    finite3(path, &format!("{field}.rpy"), p.rpy)?;
    Ok(pose(p.xyz, p.rpy))
}

fn positive(path: &Path, field: String, v: Option<f64>, shape: &str) -> Result<f64> {
    match v {
        None => Err(Error::field(
            path,
            field,
            "missing",
            format!("a {shape} needs this field"),
        )),
        Some(x) => length_ok(path, field, x),
    }
}

fn size3(path: &Path, field: &str, v: Option<[f64; 3]>, shape: &str) -> Result<[f64; 3]> {
    let Some(s) = v else {
        return Err(Error::field(
            path,
            format!("{field}.size"),
            "missing",
            format!("a {shape} needs size = [x, y, z]"),
        ));
    };
    for (i, x) in s.iter().enumerate() {
        length_ok(path, format!("{field}.size[{i}]"), *x)?;
    }
    Ok(s)
}

fn unused(path: &Path, field: &str, shape: &str, present: &[(&str, bool)]) -> Result<()> {
    for (k, p) in present {
        if *p {
            return Err(Error::field(
                path,
                format!("{field}.{k}"),
                "set",
                format!("not used by a {shape}; remove it"),
            ));
        }
    }
    Ok(())
}

fn part_primitive(path: &Path, field: &str, p: &PartSpec) -> Result<Primitive> {
    match p.shape.as_str() {
        "box" => {
            unused(
                path,
                field,
                "box",
                &[
                    ("radius", p.radius.is_some()),
                    ("length", p.length.is_some()),
                ],
            )?;
            Ok(Primitive::Box {
                size: size3(path, field, p.size, "box")?,
            })
        }
        "cylinder" => {
            unused(path, field, "cylinder", &[("size", p.size.is_some())])?;
            Ok(Primitive::Cylinder {
                radius: positive(path, format!("{field}.radius"), p.radius, "cylinder")?,
                length: positive(path, format!("{field}.length"), p.length, "cylinder")?,
            })
        }
        "sphere" => {
            unused(
                path,
                field,
                "sphere",
                &[("size", p.size.is_some()), ("length", p.length.is_some())],
            )?;
            Ok(Primitive::Sphere {
                radius: positive(path, format!("{field}.radius"), p.radius, "sphere")?,
            })
        }
        other => Err(Error::field(
            path,
            format!("{field}.shape"),
            other,
            "must be \"box\", \"cylinder\" or \"sphere\"",
        )),
    }
}

fn object_of(path: &Path, o: &ObjectSpec) -> Result<Object> {
    let grasp = pose_of(path, "object.grasp", &o.grasp)?;
    match o.shape.as_str() {
        "box" => {
            unused(
                path,
                "object",
                "box",
                &[
                    ("radius", o.radius.is_some()),
                    ("length", o.length.is_some()),
                ],
            )?;
            let s = size3(path, "object", o.size, "box")?;
            Ok(Object {
                primitive: Primitive::Box { size: s },
                shape_offset: Pose::identity(),
                grasp,
                length: s[0],
                half_width: [s[1] * 0.5, s[2] * 0.5],
            })
        }
        "cylinder" => {
            unused(path, "object", "cylinder", &[("size", o.size.is_some())])?;
            let r = positive(path, "object.radius".into(), o.radius, "cylinder")?;
            let l = positive(path, "object.length".into(), o.length, "cylinder")?;
            // the primitive's axis is z; the object's long axis is x
            let offset = pose([0.0; 3], [0.0, std::f64::consts::FRAC_PI_2, 0.0]);
            Ok(Object {
                primitive: Primitive::Cylinder {
                    radius: r,
                    length: l,
                },
                shape_offset: offset,
                grasp,
                length: l,
                half_width: [r, r],
            })
        }
        other => Err(Error::field(
            path,
            "object.shape",
            other,
            "must be \"box\" or \"cylinder\"",
        )),
    }
}
