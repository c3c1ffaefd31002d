//! Reading meshes (STL, OBJ). Robot meshes only need their points (they become convex hulls
//! for collision); obstacle meshes are also shown, as triangles, for segmentation. One reader
//! serves both, so both accept the same files.

use std::path::Path;

/// The vertices of a mesh.
pub fn load_points(path: &Path) -> Result<Vec<[f64; 3]>, String> {
    Ok(load_triangles(path)?
        .positions
        .iter()
        .map(|p| p.map(f64::from))
        .collect())
}

/// Triangles of a mesh (positions and indices), for showing a raw obstacle mesh.
pub fn load_triangles(path: &Path) -> Result<crate::draw::MeshData, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let mut out = crate::draw::MeshData::default();
    match ext.as_str() {
        "stl" => {
            let mut f = std::fs::File::open(path).map_err(|e| e.to_string())?;
            let mesh = stl_io::read_stl(&mut f).map_err(|e| format!("not a readable STL: {e}"))?;
            out.positions = mesh.vertices.iter().map(|v| [v[0], v[1], v[2]]).collect();
            out.indices = mesh
                .faces
                .iter()
                .flat_map(|t| t.vertices.iter().map(|&i| i as u32))
                .collect();
        }
        "obj" => {
            let opts = tobj::LoadOptions {
                triangulate: true,
                single_index: true,
                ..Default::default()
            };
            let (models, _) =
                tobj::load_obj(path, &opts).map_err(|e| format!("not a readable OBJ: {e}"))?;
            for m in &models {
                let base = out.positions.len() as u32;
                out.positions
                    .extend(m.mesh.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
                out.indices.extend(m.mesh.indices.iter().map(|i| i + base));
            }
        }
        other => {
            return Err(format!(
                "unsupported mesh format {other:?} (use .stl or .obj)"
            ))
        }
    }
    Ok(out)
}
