//! A link's `<visual>` elements: what the robot looks like, for the viewer and `tapom
//! render`. Planning never reads them. A visual mesh is only located here (found through the
//! same `package://` rules as collision meshes); its triangles are read when it is first
//! drawn, so loading a robot for planning does not parse megabytes of COLLADA. A visual mesh
//! that is missing does not stop planning: the viewer says so and draws that link's
//! collision geometry, as RViz keeps drawing the rest of a robot with a broken mesh.

use crate::error::{Error, Result};
use crate::geometry::Primitive;
use crate::math::Pose;
use std::path::{Path, PathBuf};

/// One `<visual>` element, in its link's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    pub origin: Pose,
    pub geometry: VisualGeometry,
    /// The URDF material's `rgba` (given inline, or by name from the robot's top-level
    /// materials), sRGB in [0, 1]. A mesh's own material colours take precedence.
    pub color: Option<[f32; 4]>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum VisualGeometry {
    Primitive(Primitive),
    Mesh {
        /// As the URDF wrote it (`package://...`).
        filename: String,
        /// Where it was found; `None` when it was not (see the module doc).
        file: Option<PathBuf>,
        scale: [f64; 3],
    },
}

/// The colour a `<visual>`'s material names, checked: four numbers in [0, 1].
pub fn material_color(
    path: &Path,
    link: &str,
    material: Option<&urdf_rs::Material>,
    robot_materials: &[urdf_rs::Material],
) -> Result<Option<[f32; 4]>> {
    let Some(m) = material else {
        return Ok(None);
    };
    let color = m.color.as_ref().or_else(|| {
        robot_materials
            .iter()
            .find(|r| r.name == m.name)
            .and_then(|r| r.color.as_ref())
    });
    let Some(c) = color else {
        return Ok(None);
    };
    let v = c.rgba.0;
    if v.iter().any(|x| !x.is_finite() || !(0.0..=1.0).contains(x)) {
        return Err(Error::urdf(
            path,
            format!(
                "link {link:?} visual: material {:?} rgba {v:?} must be four numbers in [0, 1]",
                m.name
            ),
        ));
    }
    Ok(Some([v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32]))
}

/// What a robot's `<visual>` elements hold, for `tapom info`: so a user sees before opening
/// the viewer which links will be drawn as collision geometry because a mesh was not found.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct VisualSummary {
    /// Links with at least one `<visual>`.
    pub links: usize,
    pub meshes: usize,
    pub primitives: usize,
    /// `(link, filename)` of each visual mesh not found.
    pub missing: Vec<(String, String)>,
}

impl VisualSummary {
    pub fn of(links: &[super::Link]) -> VisualSummary {
        let mut s = VisualSummary::default();
        for l in links {
            s.links += usize::from(!l.visual.is_empty());
            for v in &l.visual {
                match &v.geometry {
                    VisualGeometry::Primitive(_) => s.primitives += 1,
                    VisualGeometry::Mesh { filename, file, .. } => {
                        s.meshes += 1;
                        if file.is_none() {
                            s.missing.push((l.name.clone(), filename.clone()));
                        }
                    }
                }
            }
        }
        s
    }

    /// One line: `7 links, 7 meshes, 0 primitives` and what is missing.
    pub fn line(&self) -> String {
        let mut out = format!(
            "{} links with visual geometry: {} meshes, {} primitives",
            self.links, self.meshes, self.primitives
        );
        if !self.missing.is_empty() {
            let names: Vec<String> = self
                .missing
                .iter()
                .map(|(l, f)| format!("{l} ({f})"))
                .collect();
            out += &format!(
                "; not found, drawn as collision geometry: {}",
                names.join(", ")
            );
        }
        out
    }
}
