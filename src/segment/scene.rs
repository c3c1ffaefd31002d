//! Segmentation applied to a scene file's obstacles: what `tapom segment` and the app's
//! "Auto-segment" share. An obstacle with a `mesh` is replaced by the parts proposed for it;
//! when its mesh holds several separate obstacles, the others follow it as new obstacles.

use super::{segment, ProposedObstacle, SegmentParams, Segmentation};
use crate::error::{Error, Result};
use crate::events::Observer;
use crate::scene::file::ObstacleSpec;
use std::path::Path;

/// What became of one obstacle of the file.
#[derive(Clone, Debug)]
pub struct ObstacleReport {
    /// The obstacle's name in the file.
    pub name: String,
    pub mesh: std::path::PathBuf,
    pub segmentation: Segmentation,
    /// The names the proposed obstacles got (the first is `name`).
    pub written_as: Vec<String>,
}

/// Segments the mesh of `obstacles[index]` (its path relative to `scene_dir`).
pub fn segment_obstacle(
    obstacle: &ObstacleSpec,
    scene_path: &Path,
    field: &str,
    params: &SegmentParams,
    obs: &mut dyn Observer,
) -> Result<Segmentation> {
    let dir = scene_path.parent().unwrap_or(Path::new("."));
    let Some(mesh) = &obstacle.mesh else {
        return Err(Error::field(
            scene_path,
            format!("{field}.mesh"),
            &obstacle.name,
            "this obstacle has no mesh to segment",
        ));
    };
    let path = dir.join(mesh);
    let data = crate::mesh::load_triangles(&path)
        .map_err(|e| Error::field(scene_path, format!("{field}.mesh"), mesh, e))?;
    segment(&data, params, &obstacle.name, obs)
        .map_err(|e| Error::field(scene_path, format!("{field}.mesh"), mesh, e))
}

/// The file's obstacles with every obstacle that has a mesh and no parts (every one with a
/// mesh when `replace`) filled with proposed parts, and a report per segmented obstacle.
pub fn fill(
    obstacles: &[ObstacleSpec],
    scene_path: &Path,
    params: &SegmentParams,
    replace: bool,
    obs: &mut dyn Observer,
) -> Result<(Vec<ObstacleSpec>, Vec<ObstacleReport>)> {
    let mut taken: Vec<String> = obstacles.iter().map(|o| o.name.clone()).collect();
    let mut out = Vec::new();
    let mut reports = Vec::new();
    for (i, o) in obstacles.iter().enumerate() {
        let wanted = o.mesh.is_some() && (replace || o.parts.is_empty());
        if !wanted {
            out.push(o.clone());
            continue;
        }
        let seg = segment_obstacle(o, scene_path, &format!("obstacles[{i}]"), params, obs)?;
        let mut written_as = Vec::new();
        for (k, p) in seg.obstacles.iter().enumerate() {
            let spec = if k == 0 {
                ObstacleSpec {
                    name: o.name.clone(),
                    mesh: o.mesh.clone(),
                    parts: parts_of(p),
                }
            } else {
                let name = crate::scene::edit::fresh_name(&format!("{}_", o.name), &taken);
                taken.push(name.clone());
                ObstacleSpec {
                    name,
                    mesh: None,
                    parts: parts_of(p),
                }
            };
            written_as.push(spec.name.clone());
            out.push(spec);
        }
        reports.push(ObstacleReport {
            name: o.name.clone(),
            mesh: o.mesh.clone().unwrap_or_default(),
            segmentation: seg,
            written_as,
        });
    }
    Ok((out, reports))
}

fn parts_of(p: &ProposedObstacle) -> Vec<crate::scene::file::PartSpec> {
    p.parts.iter().map(|q| q.spec.clone()).collect()
}
