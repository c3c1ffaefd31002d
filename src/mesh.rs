//! Reading mesh vertices (STL, OBJ). tapom only needs the points: robot meshes become convex
//! hulls for collision, and obstacle meshes are shown for segmentation.

use std::path::Path;

pub fn load_points(path: &Path) -> Result<Vec<[f64; 3]>, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "stl" => {
            let mut f = std::fs::File::open(path).map_err(|e| e.to_string())?;
            let mesh = stl_io::read_stl(&mut f).map_err(|e| format!("not a readable STL: {e}"))?;
            Ok(mesh
                .vertices
                .iter()
                .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
                .collect())
        }
        "obj" => {
            let (models, _) = tobj::load_obj(path, &tobj::LoadOptions::default())
                .map_err(|e| format!("not a readable OBJ: {e}"))?;
            Ok(models
                .iter()
                .flat_map(|m| {
                    m.mesh
                        .positions
                        .chunks_exact(3)
                        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
                })
                .collect())
        }
        other => Err(format!(
            "unsupported mesh format {other:?} (use .stl or .obj)"
        )),
    }
}
