//! COLLADA (`.dae`) files, as robot descriptions use them: the vertex positions of each
//! placed geometry (what a link's collision hulls need, [`pieces`]), and for drawing the
//! robot as it looks, its triangles with their materials' diffuse colours ([`colored`]).
//! Many public robot descriptions (Kinova, Unitree Z1, the Panda and UR visual meshes) ship
//! COLLADA meshes. Normals and textures are not read: the viewer computes its own normals,
//! and a textured material is drawn in the link's URDF colour.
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

/// Reads the file into our own small tree. roxmltree parses the whole text in one pass:
/// over example-robot-data's 286 COLLADA files it reads 4.4x faster than the streaming
/// xml-rs reader this replaced, with the same points, triangles and colours; the Jaco's
/// meshes were a third of its load time.
fn parse_tree(path: &Path) -> Result<Node, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|e| format!("not a readable COLLADA file: not UTF-8 ({e})"))?;
    let doc = crate::xml::parse(text).map_err(|e| format!("not a readable COLLADA file: {e}"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "COLLADA" {
        return Err("not a COLLADA file (no COLLADA root element)".into());
    }
    Ok(node_of(root))
}

/// The element's local name, attributes, its text (every text child, joined as written)
/// and its child elements.
fn node_of(e: roxmltree::Node) -> Node {
    let mut node = Node {
        name: e.tag_name().name().to_string(),
        attrs: e
            .attributes()
            .map(|a| (a.name().to_string(), a.value().to_string()))
            .collect(),
        ..Node::default()
    };
    for c in e.children() {
        if c.is_element() {
            node.children.push(node_of(c));
        } else if let Some(t) = c.text().filter(|_| c.is_text()) {
            node.text.push_str(t);
        }
    }
    node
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

/// A mesh geometry: its positions, and its triangles grouped by the material symbol of the
/// `<triangles>`/`<polylist>`/`<polygons>` element they came from.
struct Geometry {
    points: Vec<Point3<f64>>,
    groups: Vec<(Option<String>, Vec<[u32; 3]>)>,
}

/// The triangles of one primitive element, fanned from polygons where it holds polygons.
/// Indices are into the geometry's positions (the VERTEX input); other inputs are skipped.
fn primitive_triangles(prim: &Node, n_points: usize) -> Result<Vec<[u32; 3]>, String> {
    let what = format!("<{}>", prim.name);
    let inputs: Vec<&Node> = prim.all("input").collect();
    let offset = |i: &Node| -> Result<usize, String> {
        i.attr("offset")
            .unwrap_or("0")
            .parse::<usize>()
            .map_err(|_| format!("{what}: input offset {:?} is not a count", i.attr("offset")))
    };
    let vertex = inputs
        .iter()
        .find(|i| i.attr("semantic") == Some("VERTEX"))
        .ok_or_else(|| format!("{what}: no VERTEX input"))?;
    let at = offset(vertex)?;
    let mut stride = 1;
    for i in &inputs {
        stride = stride.max(offset(i)? + 1);
    }
    if stride > 64 {
        return Err(format!("{what}: {stride} interleaved inputs"));
    }
    let index_list = |p: &Node| -> Result<Vec<u32>, String> {
        let mut out = Vec::new();
        for (k, t) in p.text.split_whitespace().enumerate() {
            if k % stride != at {
                continue;
            }
            let i: usize = t
                .parse()
                .map_err(|_| format!("{what}: index {t:?} is not a count"))?;
            if i >= n_points {
                return Err(format!(
                    "{what}: index {i} beyond the geometry's {n_points} positions"
                ));
            }
            out.push(i as u32);
        }
        Ok(out)
    };
    let fan = |poly: &[u32], out: &mut Vec<[u32; 3]>| {
        for k in 1..poly.len().saturating_sub(1) {
            out.push([poly[0], poly[k], poly[k + 1]]);
        }
    };
    let mut tris = Vec::new();
    match prim.name.as_str() {
        "triangles" => {
            for p in prim.all("p") {
                for t in index_list(p)?.chunks_exact(3) {
                    tris.push([t[0], t[1], t[2]]);
                }
            }
        }
        "polylist" => {
            let counts: Vec<usize> = prim
                .child("vcount")
                .map(|v| {
                    v.text
                        .split_whitespace()
                        .map(|t| {
                            t.parse::<usize>()
                                .map_err(|_| format!("{what}: vcount {t:?}"))
                        })
                        .collect::<Result<Vec<_>, _>>()
                })
                .transpose()?
                .unwrap_or_default();
            let idx = prim
                .child("p")
                .map(index_list)
                .transpose()?
                .unwrap_or_default();
            let mut start = 0usize;
            for c in counts {
                let end = start.saturating_add(c);
                if end > idx.len() {
                    return Err(format!("{what}: vcount asks for more indices than <p> has"));
                }
                fan(&idx[start..end], &mut tris);
                start = end;
            }
        }
        _ => {
            // <polygons>: one polygon per <p> (holes, <ph>, are not read)
            for p in prim.all("p") {
                fan(&index_list(p)?, &mut tris);
            }
        }
    }
    Ok(tris)
}

/// Every mesh geometry by id, in the geometry's own frame.
fn geometries(root: &Node) -> Result<HashMap<String, Geometry>, String> {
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
        let points: Vec<Point3<f64>> = values
            .chunks_exact(stride)
            .map(|c| Point3::new(c[0], c[1], c[2]))
            .collect();
        let mut groups = Vec::new();
        for prim in &mesh.children {
            if matches!(prim.name.as_str(), "triangles" | "polylist" | "polygons") {
                let tris = primitive_triangles(prim, points.len())
                    .map_err(|e| format!("geometry {id:?}: {e}"))?;
                groups.push((prim.attr("material").map(str::to_string), tris));
            }
        }
        out.insert(id.to_string(), Geometry { points, groups });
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

/// Walks the node tree, calling `each` with every placed geometry, its transform to the
/// file's frame, and the `instance_geometry` element (for its material bindings).
fn place<'a>(
    node: &'a Node,
    parent: &Matrix4<f64>,
    geoms: &'a HashMap<String, Geometry>,
    each: &mut dyn FnMut(&'a Geometry, &Matrix4<f64>, &'a Node),
) -> Result<(), String> {
    let m = parent * local_transform(node)?;
    for inst in node.all("instance_geometry") {
        let url = inst.attr("url").unwrap_or("").trim_start_matches('#');
        let g = geoms
            .get(url)
            .ok_or_else(|| format!("instance_geometry names unknown geometry {url:?}"))?;
        each(g, &m, inst);
    }
    for child in node.all("node") {
        place(child, &m, geoms, each)?;
    }
    Ok(())
}

fn transformed(points: &[Point3<f64>], m: &Matrix4<f64>) -> Vec<[f64; 3]> {
    points
        .iter()
        .map(|p| {
            let q = m.transform_point(p);
            [q.x, q.y, q.z]
        })
        .collect()
}

/// A file read: its geometries, and each placed one with its transform to metres in the
/// file's frame and its `instance_geometry` element (`None` without a visual scene).
struct Placed<'a> {
    geometry: &'a Geometry,
    transform: Matrix4<f64>,
    instance: Option<&'a Node>,
}

/// Walks the visual scene the `<scene>` names (or the first one), or, without a scene
/// graph, every geometry where it was modelled (in id order).
fn placed<'a>(
    root: &'a Node,
    geoms: &'a HashMap<String, Geometry>,
) -> Result<Vec<Placed<'a>>, String> {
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
                place(n, &unit, geoms, &mut |geometry, m, inst| {
                    out.push(Placed {
                        geometry,
                        transform: *m,
                        instance: Some(inst),
                    })
                })?;
            }
        }
        None => {
            let mut ids: Vec<&String> = geoms.keys().collect();
            ids.sort();
            for id in ids {
                out.push(Placed {
                    geometry: &geoms[id],
                    transform: unit,
                    instance: None,
                });
            }
        }
    }
    Ok(out)
}

/// The positions of every placed geometry, in metres, one piece per `instance_geometry`.
pub fn pieces(path: &Path) -> Result<Vec<Vec<[f64; 3]>>, String> {
    let root = parse_tree(path)?;
    let geoms = geometries(&root)?;
    let mut out: Vec<Vec<[f64; 3]>> = placed(&root, &geoms)?
        .iter()
        .map(|p| transformed(&p.geometry.points, &p.transform))
        .collect();
    out.retain(|p| !p.is_empty());
    Ok(out)
}

/// The diffuse colour of each material by id, as RGBA in [0, 1] (sRGB, as the authoring
/// tool showed it): `material/instance_effect` to the effect's `diffuse/color`. A material
/// whose diffuse is a texture has no colour here.
fn material_colors(root: &Node) -> HashMap<String, [f32; 4]> {
    let mut effects = HashMap::new();
    for e in root
        .child("library_effects")
        .into_iter()
        .flat_map(|l| l.all("effect"))
    {
        let color = e
            .child("profile_COMMON")
            .and_then(|p| p.child("technique"))
            .and_then(|t| {
                ["phong", "lambert", "blinn", "constant"]
                    .iter()
                    .find_map(|k| t.child(k))
            })
            .and_then(|s| s.child("diffuse").or_else(|| s.child("emission")))
            .and_then(|d| d.child("color"))
            .and_then(|c| numbers(c, "color").ok())
            .filter(|v| v.len() >= 3);
        if let (Some(id), Some(v)) = (e.attr("id"), color) {
            let c = |x: f64| x.clamp(0.0, 1.0) as f32;
            let a = v.get(3).copied().unwrap_or(1.0);
            effects.insert(id.to_string(), [c(v[0]), c(v[1]), c(v[2]), c(a)]);
        }
    }
    let mut out = HashMap::new();
    for m in root
        .child("library_materials")
        .into_iter()
        .flat_map(|l| l.all("material"))
    {
        let effect = m
            .child("instance_effect")
            .and_then(|i| i.attr("url"))
            .map(|u| u.trim_start_matches('#'));
        if let (Some(id), Some(c)) = (m.attr("id"), effect.and_then(|e| effects.get(e))) {
            out.insert(id.to_string(), *c);
        }
    }
    out
}

/// A triangle mesh of one placed geometry and one material, in metres in the file's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ColoredPiece {
    pub points: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// The material's diffuse RGBA (sRGB), when the file gives one.
    pub color: Option<[f32; 4]>,
}

/// What the file looks like: every placed geometry's triangles, split by material, with the
/// material colour the `instance_geometry` binds to each (`bind_material`; a material symbol
/// with no binding is taken as a material id, as exporters that skip binding mean it).
pub fn colored(path: &Path) -> Result<Vec<ColoredPiece>, String> {
    let root = parse_tree(path)?;
    let geoms = geometries(&root)?;
    let colors = material_colors(&root);
    let mut out = Vec::new();
    for p in placed(&root, &geoms)? {
        let points = transformed(&p.geometry.points, &p.transform);
        let binding = |symbol: &str| -> Option<[f32; 4]> {
            let target = p
                .instance
                .and_then(|i| i.child("bind_material"))
                .and_then(|b| b.child("technique_common"))
                .and_then(|t| {
                    t.all("instance_material")
                        .find(|m| m.attr("symbol") == Some(symbol))
                })
                .and_then(|m| m.attr("target"))
                .map(|t| t.trim_start_matches('#'))
                .unwrap_or(symbol);
            colors.get(target).copied()
        };
        for (symbol, tris) in &p.geometry.groups {
            if tris.is_empty() {
                continue;
            }
            out.push(ColoredPiece {
                points: points.clone(),
                triangles: tris.clone(),
                color: symbol.as_deref().and_then(binding),
            });
        }
    }
    Ok(out)
}
