//! The robot as a kinematic chain loaded from a URDF.
//!
//! tapom plans for one serial chain: from the URDF's root link to the tip link that holds the
//! object. Links hanging off that chain by fixed joints only (a flange, a tool, a camera
//! bracket) ride along with their parent; a movable joint off the chain is an error, because
//! its value would be unknown to the planner.

use super::hulls::MeshOptions;
use super::visual::{material_color, Visual, VisualGeometry};
use crate::error::{Error, Result};
use crate::geometry::Primitive;
use crate::math::{pose, Pose};
use nalgebra::{Unit, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Child joint frame in the parent link frame at q = 0.
    pub origin: Pose,
    pub axis: Unit<Vector3<f64>>,
    pub parent: usize,
    pub child: usize,
    /// (lower, upper); continuous joints get (-pi, pi) as their sampling range.
    pub limits: (f64, f64),
    pub velocity: f64,
    pub acceleration: Option<f64>,
}

#[derive(Clone, Debug)]
pub struct Link {
    pub name: String,
    /// Joint whose child this link is (`None` for the root).
    pub parent_joint: Option<usize>,
    /// Collision geometry in the link frame. A mesh file gives one convex hull per piece.
    pub collision: Vec<(Pose, Primitive)>,
    /// The collision mesh files and what they became, in the order of their `<collision>`.
    pub meshes: Vec<CollisionMesh>,
    /// What the link looks like (its `<visual>` elements), for drawing only.
    pub visual: Vec<Visual>,
}

/// A collision mesh file of a link and the hulls it became: one per piece (an OBJ's `o`/`g`
/// groups, as VHACD writes them; an STL or a plain OBJ is one piece).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CollisionMesh {
    pub file: PathBuf,
    /// Vertex count of each piece's hull input, in file order; one hull each.
    pub piece_vertices: Vec<usize>,
    /// Pieces parry builds no hull for (too few points, or all on a line). When there are
    /// any, the file is one hull of all its vertices instead, as before pieces were read.
    pub degenerate_pieces: usize,
    /// Vertex count of each hull tapom checks, after the bound of `max_hull_vertices`.
    pub hull_vertices: Vec<usize>,
    /// Volume the mesh's triangles enclose (m^3, scaled; meaningful for closed meshes).
    pub mesh_volume: f64,
    /// Total volume of the hulls (m^3): against `mesh_volume`, how much the hulls add.
    pub hull_volume: f64,
    /// The cached convex decomposition the hulls came from, when the link was decomposed.
    pub decomposition: Option<PathBuf>,
}

impl CollisionMesh {
    /// One line for reports: pieces, vertices in and out, volumes, and the decomposition.
    pub fn summary(&self) -> String {
        let name = self.file.file_name().unwrap_or_default().to_string_lossy();
        let n = self.hull_vertices.len();
        let ins: Vec<String> = self.piece_vertices.iter().map(|v| v.to_string()).collect();
        let outs: Vec<String> = self.hull_vertices.iter().map(|v| v.to_string()).collect();
        let mut s = format!(
            "mesh {name}: {n} hull{} of {} vertices (from {})",
            if n == 1 { "" } else { "s" },
            outs.join(" + "),
            ins.join(" + ")
        );
        if self.mesh_volume > 0.0 {
            s += &format!(
                ", volume {:.3e} m^3 against the mesh's {:.3e} ({:+.1} %)",
                self.hull_volume,
                self.mesh_volume,
                100.0 * (self.hull_volume / self.mesh_volume - 1.0)
            );
        } else {
            s += &format!(", volume {:.3e} m^3", self.hull_volume);
        }
        if let Some(d) = &self.decomposition {
            s += &format!(", decomposed (cache {})", d.display());
        }
        if self.degenerate_pieces > 0 {
            s += &format!(
                " ({} pieces without a hull: one hull of the whole file)",
                self.degenerate_pieces
            );
        }
        s
    }
}

/// A serial chain with fixed attachments. Links are stored parents-first so forward
/// kinematics is a single pass.
#[derive(Clone, Debug)]
pub struct Robot {
    pub name: String,
    pub urdf: PathBuf,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    /// Actuated joints in chain order (the order of a configuration vector).
    pub active: Vec<usize>,
    /// For each joint: index into the configuration vector, or None when fixed.
    pub joint_dof: Vec<Option<usize>>,
    /// Index of the tip link.
    pub tip: usize,
    /// Rigid group of each link: links joined only by fixed joints share a group.
    pub rigid_group: Vec<usize>,
    /// Every link the URDF names, on the chain or not: a MoveIt SRDF covers the whole robot,
    /// and a pair off the chain is not a typo.
    pub urdf_links: Vec<String>,
}

impl Robot {
    pub fn dof(&self) -> usize {
        self.active.len()
    }

    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    pub fn joint_names(&self) -> Vec<String> {
        self.active
            .iter()
            .map(|&j| self.joints[j].name.clone())
            .collect()
    }

    pub fn limits(&self) -> Vec<(f64, f64)> {
        self.active.iter().map(|&j| self.joints[j].limits).collect()
    }

    /// Loads `urdf` and extracts the chain from its root to `tip`, meshes as
    /// [`MeshOptions::default`] treats them.
    pub fn from_urdf(urdf: &Path, tip: &str) -> Result<Robot> {
        Self::from_urdf_with(urdf, tip, &MeshOptions::default(), &[])
    }

    /// Like [`Robot::from_urdf`], with the named movable joints locked at the given values:
    /// each becomes a fixed joint at that value. That is how a description with a gripper
    /// (Panda's two prismatic fingers branch off the arm) becomes one serial chain, and how
    /// an arm is planned with some joints held. A locked joint's error starts with
    /// "locked joint" so the scene loader can name its field.
    pub fn from_urdf_locked(urdf: &Path, tip: &str, locked: &[(String, f64)]) -> Result<Robot> {
        Self::from_urdf_with(urdf, tip, &MeshOptions::default(), locked)
    }

    /// [`Robot::from_urdf_locked`] with the collision meshes decomposed and bounded as
    /// `opts` says.
    pub fn from_urdf_with(
        urdf: &Path,
        tip: &str,
        opts: &MeshOptions,
        locked: &[(String, f64)],
    ) -> Result<Robot> {
        let text =
            std::fs::read_to_string(urdf).map_err(|e| Error::io(urdf, "cannot read URDF", e))?;
        let parsed = urdf_rs::read_from_string(&text)
            .map_err(|e| Error::urdf(urdf, format!("not a valid URDF: {e}")))?;
        Self::from_parsed(urdf, &parsed, tip, opts, locked)
    }

    fn from_parsed(
        path: &Path,
        u: &urdf_rs::Robot,
        tip: &str,
        opts: &MeshOptions,
        locked: &[(String, f64)],
    ) -> Result<Robot> {
        for (name, v) in locked {
            let Some(j) = u.joints.iter().find(|j| &j.name == name) else {
                return Err(Error::urdf(
                    path,
                    format!("locked joint {name:?}: no such joint in the URDF"),
                ));
            };
            let movable = !matches!(j.joint_type, urdf_rs::JointType::Fixed);
            let continuous = matches!(j.joint_type, urdf_rs::JointType::Continuous);
            if !movable {
                return Err(Error::urdf(
                    path,
                    format!("locked joint {name:?}: already fixed"),
                ));
            }
            let (lo, hi) = (j.limit.lower, j.limit.upper);
            let inside = lo - 1e-12 <= *v && *v <= hi + 1e-12;
            if !v.is_finite() || (!continuous && !inside) {
                return Err(Error::urdf(
                    path,
                    format!("locked joint {name:?}: value {v} is outside its limits [{lo}, {hi}]"),
                ));
            }
        }
        let names: HashMap<&str, usize> = u
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        if names.len() != u.links.len() {
            return Err(Error::urdf(path, "two links share a name"));
        }
        let Some(&tip_urdf) = names.get(tip) else {
            let mut known: Vec<&str> = u.links.iter().map(|l| l.name.as_str()).collect();
            known.sort_unstable();
            return Err(Error::urdf(
                path,
                format!("unknown tip link {tip:?}; links are: {}", known.join(", ")),
            ));
        };
        // parent joint of each URDF link
        let mut parent_of: Vec<Option<usize>> = vec![None; u.links.len()];
        for (ji, j) in u.joints.iter().enumerate() {
            let (Some(&p), Some(&c)) = (
                names.get(j.parent.link.as_str()),
                names.get(j.child.link.as_str()),
            ) else {
                return Err(Error::urdf(
                    path,
                    format!(
                        "joint {:?} names a link that does not exist ({:?} -> {:?})",
                        j.name, j.parent.link, j.child.link
                    ),
                ));
            };
            if p == c {
                return Err(Error::urdf(
                    path,
                    format!(
                        "joint {:?} connects link {:?} to itself",
                        j.name, j.child.link
                    ),
                ));
            }
            if parent_of[c].is_some() {
                return Err(Error::urdf(
                    path,
                    format!("link {:?} has two parent joints: not a tree", j.child.link),
                ));
            }
            parent_of[c] = Some(ji);
        }
        let roots: Vec<usize> = (0..u.links.len())
            .filter(|&i| parent_of[i].is_none())
            .collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots.iter().map(|&i| u.links[i].name.as_str()).collect();
            return Err(Error::urdf(
                path,
                format!(
                    "expected one root link, found {}: {}",
                    roots.len(),
                    names.join(", ")
                ),
            ));
        }
        // chain root -> tip (also detects cycles)
        let mut on_chain = vec![false; u.links.len()];
        let mut l = tip_urdf;
        let mut steps = 0;
        on_chain[l] = true;
        while let Some(j) = parent_of[l] {
            l = names[u.joints[j].parent.link.as_str()];
            on_chain[l] = true;
            steps += 1;
            if steps > u.links.len() {
                return Err(Error::urdf(path, "the joints form a cycle"));
            }
        }
        // order links parents-first by repeated expansion from the root
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); u.links.len()];
        for (ji, j) in u.joints.iter().enumerate() {
            children[names[j.parent.link.as_str()]].push(ji);
        }
        let mut order = vec![roots[0]];
        let mut k = 0;
        while k < order.len() {
            for &ji in &children[order[k]] {
                order.push(names[u.joints[ji].child.link.as_str()]);
            }
            k += 1;
        }
        let mut new_index = vec![usize::MAX; u.links.len()];
        for (ni, &li) in order.iter().enumerate() {
            new_index[li] = ni;
        }
        let mut links = Vec::with_capacity(order.len());
        let mut joints = Vec::new();
        let mut active = Vec::new();
        let mut joint_dof = Vec::new();
        let mut rigid_group = Vec::with_capacity(order.len());
        let base_dir = path.parent().unwrap_or(Path::new("."));
        for &li in &order {
            let ul = &u.links[li];
            let mut parent_joint = None;
            let mut group = links.len();
            if let Some(ji) = parent_of[li] {
                let uj = &u.joints[ji];
                let lock = locked.iter().find(|(n, _)| n == &uj.name).map(|(_, v)| *v);
                let kind = match &uj.joint_type {
                    _ if lock.is_some() => JointKind::Fixed,
                    urdf_rs::JointType::Revolute => JointKind::Revolute,
                    urdf_rs::JointType::Continuous => JointKind::Continuous,
                    urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                    urdf_rs::JointType::Fixed => JointKind::Fixed,
                    other => {
                        return Err(Error::urdf(path, format!("joint {:?}: type {other:?} is not supported (revolute, continuous, prismatic, fixed)", uj.name)))
                    }
                };
                if kind != JointKind::Fixed && !on_chain[li] {
                    return Err(Error::urdf(
                        path,
                        format!(
                            "not a serial chain to {tip:?}: movable joint {:?} branches off (only fixed joints may hang off the chain; a scene can lock it with robot.locked_joints)",
                            uj.name
                        ),
                    ));
                }
                let axis_v = Vector3::from(uj.axis.xyz.0);
                if kind != JointKind::Fixed
                    && !(axis_v.norm() > 1e-9 && axis_v.iter().all(|v| v.is_finite()))
                {
                    return Err(Error::urdf(
                        path,
                        format!(
                            "joint {:?}: axis {:?} is not a direction",
                            uj.name, uj.axis.xyz.0
                        ),
                    ));
                }
                let axis = Unit::try_new(axis_v, 1e-12).unwrap_or(Vector3::x_axis());
                let origin_vals = uj.origin.xyz.0.iter().chain(uj.origin.rpy.0.iter());
                if origin_vals.clone().any(|v| !v.is_finite()) {
                    return Err(Error::urdf(
                        path,
                        format!("joint {:?}: origin has a non-finite number", uj.name),
                    ));
                }
                let limits = match kind {
                    JointKind::Continuous => (-std::f64::consts::PI, std::f64::consts::PI),
                    JointKind::Fixed => (0.0, 0.0),
                    _ => {
                        let (lo, hi) = (uj.limit.lower, uj.limit.upper);
                        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                            return Err(Error::urdf(
                                path,
                                format!("joint {:?}: limits [{lo}, {hi}] are not a range", uj.name),
                            ));
                        }
                        (lo, hi)
                    }
                };
                let acc = uj.limit.acceleration;
                let jn = joints.len();
                let mut origin = pose(uj.origin.xyz.0, uj.origin.rpy.0);
                if let Some(v) = lock {
                    // the joint's motion at the locked value folded into its fixed origin
                    origin = match &uj.joint_type {
                        urdf_rs::JointType::Prismatic => {
                            origin * nalgebra::Translation3::from(axis.into_inner() * v)
                        }
                        _ => origin * nalgebra::UnitQuaternion::from_axis_angle(&axis, v),
                    };
                }
                joints.push(Joint {
                    name: uj.name.clone(),
                    kind,
                    origin,
                    axis,
                    parent: new_index[names[uj.parent.link.as_str()]],
                    child: links.len(),
                    limits,
                    velocity: uj.limit.velocity,
                    acceleration: (acc.is_finite() && acc > 0.0).then_some(acc),
                });
                if kind == JointKind::Fixed {
                    joint_dof.push(None);
                    group = rigid_group[new_index[names[uj.parent.link.as_str()]]];
                } else {
                    joint_dof.push(Some(active.len()));
                    active.push(jn);
                }
                parent_joint = Some(jn);
            }
            rigid_group.push(group);
            let mut collision = Vec::new();
            let mut meshes = Vec::new();
            for c in &ul.collision {
                let (shapes, mesh) = geometry(
                    path,
                    base_dir,
                    &ul.name,
                    &c.origin,
                    &c.geometry,
                    "collision",
                    opts,
                )?;
                collision.extend(shapes);
                meshes.extend(mesh);
            }
            let mut visual = Vec::new();
            for v in &ul.visual {
                let color = material_color(path, &ul.name, v.material.as_ref(), &u.materials)?;
                if let urdf_rs::Geometry::Mesh { filename, scale } = &v.geometry {
                    // located now, read when drawn (robot/visual.rs)
                    check_origin(path, &ul.name, "visual", &v.origin)?;
                    let scale = check_scale(path, &ul.name, "visual", scale.map(|s| s.0))?;
                    visual.push(Visual {
                        origin: pose(v.origin.xyz.0, v.origin.rpy.0),
                        geometry: VisualGeometry::Mesh {
                            filename: filename.clone(),
                            file: resolve_resource(base_dir, filename),
                            scale,
                        },
                        color,
                    });
                } else {
                    let (shapes, _) = geometry(
                        path,
                        base_dir,
                        &ul.name,
                        &v.origin,
                        &v.geometry,
                        "visual",
                        opts,
                    )?;
                    visual.extend(shapes.into_iter().map(|(origin, p)| Visual {
                        origin,
                        geometry: VisualGeometry::Primitive(p),
                        color,
                    }));
                }
            }
            links.push(Link {
                name: ul.name.clone(),
                parent_joint,
                collision,
                meshes,
                visual,
            });
        }
        if active.is_empty() {
            return Err(Error::urdf(
                path,
                format!(
                    "the chain from {:?} to {tip:?} has no movable joint",
                    u.links[roots[0]].name
                ),
            ));
        }
        Ok(Robot {
            name: u.name.clone(),
            urdf: path.to_path_buf(),
            tip: new_index[tip_urdf],
            links,
            joints,
            active,
            joint_dof,
            rigid_group,
            urdf_links: u.links.iter().map(|l| l.name.clone()).collect(),
        })
    }
}

/// A shape in its link's frame.
type Shape = (Pose, Primitive);

/// An element's `<origin>`: finite, and within the scene's bounds (parry's GJK/EPA fail
/// far beyond them).
fn check_origin(path: &Path, link: &str, what: &str, origin: &urdf_rs::Pose) -> Result<()> {
    let all = || origin.xyz.0.iter().chain(origin.rpy.0.iter());
    let bad = |m: &str| Err(Error::urdf(path, format!("link {link:?} {what}: {m}")));
    if all().any(|v| !v.is_finite()) {
        return bad("origin has a non-finite number");
    }
    if all().any(|v| v.abs() > 1e4) {
        return bad("origin has a number beyond 1e4");
    }
    Ok(())
}

/// A mesh's `scale` (default 1): finite, non-zero and within 1e4.
fn check_scale(path: &Path, link: &str, what: &str, scale: Option<[f64; 3]>) -> Result<[f64; 3]> {
    let s = scale.unwrap_or([1.0; 3]);
    if s.iter()
        .any(|v| !v.is_finite() || *v == 0.0 || v.abs() > 1e4)
    {
        return Err(Error::urdf(
            path,
            format!(
                "link {link:?} {what}: mesh scale {s:?} must be finite, non-zero and within 1e4"
            ),
        ));
    }
    Ok(s)
}

/// One `<collision>` or `<visual>` element: its shapes (one per mesh piece), and for a mesh
/// what its file became.
fn geometry(
    path: &Path,
    base_dir: &Path,
    link: &str,
    origin: &urdf_rs::Pose,
    g: &urdf_rs::Geometry,
    what: &str,
    opts: &MeshOptions,
) -> Result<(Vec<Shape>, Option<CollisionMesh>)> {
    let bad = |m: String| Error::urdf(path, format!("link {link:?} {what}: {m}"));
    // the same bounds as a scene's shapes (scene/load.rs): parry's GJK/EPA fail far beyond
    let pos = |v: f64, name: &str| -> Result<f64> {
        if v.is_finite() && v > 0.0 && (1e-6..=1e4).contains(&v) {
            Ok(v)
        } else {
            Err(bad(format!(
                "{name} = {v} must be > 0 and within [1e-6, 1e4] m"
            )))
        }
    };
    check_origin(path, link, what, origin)?;
    let at = pose(origin.xyz.0, origin.rpy.0);
    let prim = match g {
        urdf_rs::Geometry::Box { size } => {
            for (k, v) in size.0.iter().enumerate() {
                pos(*v, ["size x", "size y", "size z"][k])?;
            }
            Primitive::Box { size: size.0 }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => Primitive::Cylinder {
            radius: pos(*radius, "radius")?,
            length: pos(*length, "length")?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => {
            if !(length.is_finite() && *length >= 0.0) {
                return Err(bad(format!("length = {length} must be >= 0")));
            }
            Primitive::Capsule {
                radius: pos(*radius, "radius")?,
                length: *length,
            }
        }
        urdf_rs::Geometry::Sphere { radius } => Primitive::Sphere {
            radius: pos(*radius, "radius")?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let file = resolve_resource(base_dir, filename).ok_or_else(|| bad(format!("mesh {filename:?} not found (looked next to the URDF, its parent folders and ROS_PACKAGE_PATH)")))?;
            let s = check_scale(path, link, what, scale.map(|s| s.0))?;
            let read = crate::mesh::load_piece_meshes(&file)
                .map_err(|e| bad(format!("mesh {}: {e}", file.display())))?;
            let scaled = |pts: &[[f64; 3]]| -> Vec<[f64; 3]> {
                pts.iter()
                    .map(|p| [p[0] * s[0], p[1] * s[1], p[2] * s[2]])
                    .collect()
            };
            if read.iter().flat_map(|p| &p.points).any(|p| {
                p.iter().any(|c| {
                    !c.is_finite() || c.abs() * s[0].abs().max(s[1].abs()).max(s[2].abs()) > 1e4
                })
            }) {
                return Err(bad(format!(
                    "mesh {}: a vertex is not finite or lies beyond 1e4 m",
                    file.display()
                )));
            }
            let mesh_volume: f64 = read
                .iter()
                .map(|p| super::hulls::enclosed_volume(&scaled(&p.points), &p.triangles))
                .sum();
            // a single concave piece is cut into convex ones when the link asks for it
            let (pieces, decomposition) = if opts.decomposes(link) && read.len() == 1 {
                let (pieces, cache) =
                    super::hulls::decompose_cached(&file, &read[0].points, &read[0].triangles)
                        .map_err(|e| bad(format!("mesh {}: {e}", file.display())))?;
                (pieces, Some(cache))
            } else {
                (read.iter().map(|p| p.points.clone()).collect(), None)
            };
            let pieces: Vec<Vec<[f64; 3]>> = pieces.iter().map(|p| scaled(p)).collect();
            let max_v = opts.max_hull_vertices.max(8);
            let bounded: Vec<Option<Vec<[f64; 3]>>> = pieces
                .iter()
                .map(|p| super::hulls::bounded_hull(p, max_v))
                .collect();
            // a piece with no volume (a flat plate) keeps its points: parry still makes it a
            // flat hull, and it has no bound to apply
            let hulls: Vec<Primitive> = bounded
                .iter()
                .zip(&pieces)
                .map(|(b, p)| Primitive::ConvexHull {
                    points: b.clone().unwrap_or_else(|| p.clone()),
                })
                .collect();
            if hulls.is_empty() {
                return Err(bad(format!(
                    "mesh {}: no convex hull (flat or empty)",
                    file.display()
                )));
            }
            let degenerate = bounded
                .iter()
                .zip(&hulls)
                .filter(|(_, h)| h.to_shape().is_none())
                .count();
            let mut info = CollisionMesh {
                file: file.clone(),
                piece_vertices: pieces.iter().map(Vec::len).collect(),
                degenerate_pieces: degenerate,
                hull_vertices: Vec::new(),
                mesh_volume,
                hull_volume: 0.0,
                decomposition,
            };
            let hulls = if degenerate == 0 {
                hulls
            } else {
                // a degenerate piece has no hull: the file is one hull of all its vertices,
                // which contains every piece (conservative, as before pieces were read)
                let points: Vec<[f64; 3]> = pieces.concat();
                info.piece_vertices = vec![points.len()];
                let all = super::hulls::bounded_hull(&points, max_v)
                    .map(|points| Primitive::ConvexHull { points })
                    .filter(|h| h.to_shape().is_some())
                    .ok_or_else(|| {
                        bad(format!(
                            "mesh {}: no convex hull (flat or empty)",
                            file.display()
                        ))
                    })?;
                vec![all]
            };
            for h in &hulls {
                if let Primitive::ConvexHull { points } = h {
                    info.hull_vertices.push(points.len());
                    info.hull_volume += super::hulls::hull_volume(points);
                }
            }
            return Ok((hulls.into_iter().map(|h| (at, h)).collect(), Some(info)));
        }
    };
    Ok((vec![(at, prim)], None))
}

/// Finds a file named the way ROS names them (a URDF's meshes, a scene's `robot.urdf`): a
/// plain path relative to `base_dir`, `file://`, or `package://pkg/rest`, looked up in each
/// ROS_PACKAGE_PATH folder (as `<folder>/pkg/rest` or `<folder>/rest`) and then in
/// `base_dir`'s parent folders. `None` when no candidate exists.
pub fn resolve_resource(base_dir: &Path, filename: &str) -> Option<PathBuf> {
    if let Some(rest) = filename.strip_prefix("file://") {
        let p = PathBuf::from(rest);
        return p.exists().then_some(p);
    }
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, inner) = rest.split_once('/')?;
        let mut roots: Vec<PathBuf> = std::env::var_os("ROS_PACKAGE_PATH")
            .map(|v| std::env::split_paths(&v).collect())
            .unwrap_or_default();
        roots.extend(base_dir.ancestors().map(Path::to_path_buf));
        for r in roots {
            for cand in [r.join(pkg).join(inner), r.join(inner)] {
                if cand.exists() {
                    return Some(cand);
                }
            }
        }
        return None;
    }
    let p = base_dir.join(filename);
    p.exists().then_some(p)
}
