//! The vertex positions of a COLLADA (`.dae`) file, one piece per placed geometry: what a
//! robot's collision hulls need, and no more (no faces, normals or materials). Many public
//! robot descriptions (Kinova, Unitree Z1, the UR visual meshes) ship only COLLADA meshes.
//!
//! Read: `asset/unit@meter` (scale to metres), the visual scene's node tree with its
//! `matrix`, `translate`, `rotate` and `scale` transforms in document order, and each
//! `instance_geometry`'s mesh positions (the `source` its `vertices` name as POSITION, with
//! the accessor's stride). A file without a visual scene gives every geometry untransformed.
//! `up_axis` other than Z_UP is an error rather than a guess: ROS tools disagree on whether
//! to rotate such files, and a wrong guess would put the hull beside the link.

use nalgebra::{Matrix4, Point3, Rotation3, Unit, Vector3};
use std::collections::HashMap;
use std::path::Path;
use xml::reader::{EventReader, XmlEvent};

/// An element: local name, attributes, its own text, children.
#[derive(Default)]
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    text: String,
    children: Vec<Node>,
}

impl Node {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
    fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }
    fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn parse_tree(path: &Path) -> Result<Node, String> {
    let f = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut stack: Vec<Node> = vec![Node::default()];
    for ev in EventReader::new(std::io::BufReader::new(f)) {
        match ev.map_err(|e| format!("not a readable COLLADA file: {e}"))? {
            XmlEvent::StartElement {
                name, attributes, ..
            } => stack.push(Node {
                name: name.local_name,
                attrs: attributes
                    .into_iter()
                    .map(|a| (a.name.local_name, a.value))
                    .collect(),
                ..Node::default()
            }),
            XmlEvent::EndElement { .. } => {
                let done = stack.pop().ok_or("unbalanced XML")?;
                stack
                    .last_mut()
                    .ok_or("unbalanced XML")?
                    .children
                    .push(done);
            }
            XmlEvent::Characters(t) => {
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&t);
                }
            }
            _ => {}
        }
    }
    let mut doc = stack.pop().ok_or("empty file")?;
    doc.children
        .pop()
        .filter(|r| r.name == "COLLADA")
        .ok_or_else(|| "not a COLLADA file (no COLLADA root element)".to_string())
}

fn numbers(node: &Node, what: &str) -> Result<Vec<f64>, String> {
    node.text
        .split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{what}: {t:?} is not a finite number"))
        })
        .collect()
}

/// Positions of each geometry by id, in the geometry's own frame.
fn geometries(root: &Node) -> Result<HashMap<String, Vec<Point3<f64>>>, String> {
    let mut out = HashMap::new();
    let Some(lib) = root.child("library_geometries") else {
        return Ok(out);
    };
    for g in lib.all("geometry") {
        let (Some(id), Some(mesh)) = (g.attr("id"), g.child("mesh")) else {
            continue; // splines and other non-mesh geometry have no hull to give
        };
        let source_id = mesh
            .child("vertices")
            .and_then(|v| {
                v.all("input")
                    .find(|i| i.attr("semantic") == Some("POSITION"))
            })
            .and_then(|i| i.attr("source"))
            .map(|s| s.trim_start_matches('#'))
            .ok_or_else(|| format!("geometry {id:?}: no vertices with a POSITION input"))?;
        let source = mesh
            .all("source")
            .find(|s| s.attr("id") == Some(source_id))
            .ok_or_else(|| format!("geometry {id:?}: no source {source_id:?}"))?;
        let values = numbers(
            source
                .child("float_array")
                .ok_or_else(|| format!("source {source_id:?}: no float_array"))?,
            &format!("source {source_id:?}"),
        )?;
        let stride = source
            .child("technique_common")
            .and_then(|t| t.child("accessor"))
            .and_then(|a| a.attr("stride"))
            .and_then(|s| s.parse::<usize>().ok())
            .unwrap_or(3);
        if stride < 3 {
            return Err(format!("source {source_id:?}: stride {stride} < 3"));
        }
        let pts = values
            .chunks_exact(stride)
            .map(|c| Point3::new(c[0], c[1], c[2]))
            .collect();
        out.insert(id.to_string(), pts);
    }
    Ok(out)
}

/// A node's own transform: its transform elements composed in document order.
fn local_transform(node: &Node) -> Result<Matrix4<f64>, String> {
    let mut m = Matrix4::identity();
    for c in &node.children {
        let v = || numbers(c, &format!("<{}>", c.name));
        let t = match c.name.as_str() {
            "matrix" => {
                let v = v()?;
                if v.len() != 16 {
                    return Err(format!("<matrix> has {} numbers, not 16", v.len()));
                }
                Matrix4::from_row_slice(&v)
            }
            "translate" => {
                let v = v()?;
                if v.len() != 3 {
                    return Err("<translate> needs 3 numbers".into());
                }
                Matrix4::new_translation(&Vector3::new(v[0], v[1], v[2]))
            }
            "rotate" => {
                let v = v()?;
                if v.len() != 4 {
                    return Err("<rotate> needs 4 numbers".into());
                }
                let axis = Vector3::new(v[0], v[1], v[2]);
                match Unit::try_new(axis, 1e-12) {
                    Some(a) => Rotation3::from_axis_angle(&a, v[3].to_radians()).to_homogeneous(),
                    None => Matrix4::identity(),
                }
            }
            "scale" => {
                let v = v()?;
                if v.len() != 3 {
                    return Err("<scale> needs 3 numbers".into());
                }
                Matrix4::new_nonuniform_scaling(&Vector3::new(v[0], v[1], v[2]))
            }
            _ => continue,
        };
        m *= t;
    }
    Ok(m)
}

fn place(
    node: &Node,
    parent: &Matrix4<f64>,
    geoms: &HashMap<String, Vec<Point3<f64>>>,
    out: &mut Vec<Vec<[f64; 3]>>,
) -> Result<(), String> {
    let m = parent * local_transform(node)?;
    for inst in node.all("instance_geometry") {
        let url = inst.attr("url").unwrap_or("").trim_start_matches('#');
        let pts = geoms
            .get(url)
            .ok_or_else(|| format!("instance_geometry names unknown geometry {url:?}"))?;
        out.push(
            pts.iter()
                .map(|p| {
                    let q = m.transform_point(p);
                    [q.x, q.y, q.z]
                })
                .collect(),
        );
    }
    for child in node.all("node") {
        place(child, &m, geoms, out)?;
    }
    Ok(())
}

/// The positions of every placed geometry, in metres, one piece per `instance_geometry`.
pub fn pieces(path: &Path) -> Result<Vec<Vec<[f64; 3]>>, String> {
    let root = parse_tree(path)?;
    let asset = root.child("asset");
    let up = asset
        .and_then(|a| a.child("up_axis"))
        .map(|u| u.text.trim().to_string())
        .unwrap_or_else(|| "Y_UP".into());
    if up != "Z_UP" {
        return Err(format!(
            "COLLADA up_axis {up} is not supported (only Z_UP; export the mesh with Z up, or as STL or OBJ)"
        ));
    }
    let meter = asset
        .and_then(|a| a.child("unit"))
        .and_then(|u| u.attr("meter"))
        .map(|m| {
            m.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| format!("unit meter={m:?} is not a positive number"))
        })
        .transpose()?
        .unwrap_or(1.0);
    let geoms = geometries(&root)?;
    let unit = Matrix4::new_scaling(meter);
    let mut out = Vec::new();
    let scene_url = root
        .child("scene")
        .and_then(|s| s.child("instance_visual_scene"))
        .and_then(|i| i.attr("url"))
        .map(|u| u.trim_start_matches('#').to_string());
    let scenes: Vec<&Node> = root
        .child("library_visual_scenes")
        .map(|l| l.all("visual_scene").collect())
        .unwrap_or_default();
    let scene = scenes
        .iter()
        .find(|s| {
            scene_url
                .as_deref()
                .is_some_and(|u| s.attr("id") == Some(u))
        })
        .or(scenes.first());
    match scene {
        Some(vs) => {
            for n in vs.all("node") {
                place(n, &unit, &geoms, &mut out)?;
            }
        }
        None => {
            // no scene graph: every geometry where it was modelled
            let mut ids: Vec<&String> = geoms.keys().collect();
            ids.sort();
            for id in ids {
                out.push(
                    geoms[id]
                        .iter()
                        .map(|p| [p.x * meter, p.y * meter, p.z * meter])
                        .collect(),
                );
            }
        }
    }
    out.retain(|p| !p.is_empty());
    Ok(out)
}
