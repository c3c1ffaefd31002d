//! Reading meshes (STL, OBJ, COLLADA). Robot collision meshes only need their points (they
//! become convex hulls, one per piece: see [`load_pieces`]); a robot's visual meshes are
//! drawn as they look, triangles with their materials' colours ([`load_visual`]); obstacle
//! meshes are also shown, as triangles, for segmentation. One reader serves all three, so
//! they accept the same STL and OBJ files; COLLADA (`.dae`, which many public robot
//! descriptions ship) serves robot links, not obstacles.

mod collada;

use std::path::Path;

fn is_collada(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("dae"))
}

/// The vertices of a mesh, all pieces together.
pub fn load_points(path: &Path) -> Result<Vec<[f64; 3]>, String> {
    if is_collada(path) {
        return Ok(collada::pieces(path)?.into_iter().flatten().collect());
    }
    Ok(load_triangles(path)?
        .positions
        .iter()
        .map(|p| p.map(f64::from))
        .collect())
}

/// The vertices of a mesh, piece by piece. An OBJ's pieces are its objects and groups (`o`
/// and `g` lines, as VHACD writes one per convex piece); the vertices of a piece are those
/// its faces use. A plain OBJ and an STL are one piece. Runs that tobj splits only because
/// the material changes (`usemtl` inside one object) stay one piece. A COLLADA file's pieces
/// are its placed geometries (`instance_geometry`), in metres.
pub fn load_pieces(path: &Path) -> Result<Vec<Vec<[f64; 3]>>, String> {
    if is_collada(path) {
        return collada::pieces(path);
    }
    let (mesh, starts) = read(path)?;
    let mut ends: Vec<usize> = starts.iter().skip(1).copied().collect();
    ends.push(mesh.positions.len());
    Ok(starts
        .iter()
        .zip(ends)
        .map(|(&a, b)| {
            mesh.positions[a..b]
                .iter()
                .map(|p| p.map(f64::from))
                .collect::<Vec<_>>()
        })
        .filter(|p| !p.is_empty())
        .collect())
}

/// Each piece's vertices and triangles (indices into its own vertices), as [`load_pieces`]
/// splits them: what a convex decomposition and a volume need.
pub fn load_piece_meshes(path: &Path) -> Result<Vec<PieceMesh>, String> {
    if is_collada(path) {
        // points only (see the module doc): no volume, and nothing VHACD could cut
        return Ok(collada::pieces(path)?
            .into_iter()
            .map(|points| PieceMesh {
                points,
                triangles: Vec::new(),
            })
            .collect());
    }
    let (mesh, starts) = read(path)?;
    let mut ends: Vec<usize> = starts.iter().skip(1).copied().collect();
    ends.push(mesh.positions.len());
    let mut out: Vec<PieceMesh> = starts
        .iter()
        .zip(&ends)
        .map(|(&a, &b)| PieceMesh {
            points: mesh.positions[a..b]
                .iter()
                .map(|p| p.map(f64::from))
                .collect(),
            triangles: Vec::new(),
        })
        .collect();
    for t in mesh.indices.chunks_exact(3) {
        let first = t[0] as usize;
        let Some(k) = starts.iter().rposition(|&s| s <= first) else {
            continue;
        };
        let (a, b) = (starts[k], ends[k]);
        if t.iter().all(|&i| (i as usize) >= a && (i as usize) < b) {
            out[k]
                .triangles
                .push([t[0] - a as u32, t[1] - a as u32, t[2] - a as u32]);
        }
    }
    out.retain(|p| !p.points.is_empty());
    Ok(out)
}

/// One piece of a mesh file.
#[derive(Clone, Debug, Default)]
pub struct PieceMesh {
    pub points: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Triangles of a mesh (positions and indices), for showing a raw obstacle mesh.
pub fn load_triangles(path: &Path) -> Result<crate::draw::MeshData, String> {
    Ok(read(path)?.0)
}

/// A part of a visual mesh that has one colour: its triangles (positions in the file's
/// units, STL and OBJ; metres for COLLADA) and its material's RGBA in [0, 1] as the file
/// gives it (sRGB), `None` when the file has no material for it.
#[derive(Clone, Debug, Default)]
pub struct ColoredMesh {
    pub mesh: crate::draw::MeshData,
    pub color: Option<[f32; 4]>,
}

/// A visual mesh as it looks, one [`ColoredMesh`] per material: an STL is one uncoloured
/// part; an OBJ's parts are its material runs, coloured by the MTL's `Kd` (and `d`) when
/// the library is found; a COLLADA file's are its placed geometries' material groups.
pub fn load_visual(path: &Path) -> Result<Vec<ColoredMesh>, String> {
    let f32s = |p: &[f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
    let mut out = Vec::new();
    if is_collada(path) {
        for piece in collada::colored(path)? {
            out.push(ColoredMesh {
                mesh: compact(
                    &piece.points.iter().map(f32s).collect::<Vec<_>>(),
                    piece.triangles.iter().flatten().copied(),
                ),
                color: piece.color,
            });
        }
        return Ok(out);
    }
    let is_obj = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    if !is_obj {
        return Ok(vec![ColoredMesh {
            mesh: read(path)?.0,
            color: None,
        }]);
    }
    let (models, materials) = load_obj(path)?;
    // a missing or broken MTL leaves the parts uncoloured, as other viewers do
    let materials = materials.unwrap_or_default();
    for m in &models {
        let n = m.mesh.positions.len() / 3;
        if m.mesh.indices.iter().any(|&i| i as usize >= n) {
            return Err(format!(
                "object {:?}: a face index beyond its vertices",
                m.name
            ));
        }
        let color = m
            .mesh
            .material_id
            .and_then(|k| materials.get(k))
            .and_then(|mat| {
                mat.diffuse.map(|d| {
                    let c = |x: f32| {
                        if x.is_finite() {
                            x.clamp(0.0, 1.0)
                        } else {
                            1.0
                        }
                    };
                    [
                        c(d[0]),
                        c(d[1]),
                        c(d[2]),
                        mat.dissolve.map(c).unwrap_or(1.0),
                    ]
                })
            });
        out.push(ColoredMesh {
            mesh: crate::draw::MeshData {
                positions: m
                    .mesh
                    .positions
                    .chunks_exact(3)
                    .map(|p| [p[0], p[1], p[2]])
                    .collect(),
                indices: m.mesh.indices.clone(),
                ..Default::default()
            },
            color,
        });
    }
    out.retain(|c| !c.mesh.indices.is_empty());
    Ok(out)
}

/// An OBJ's materials, `Err` when its MTL is missing or broken.
type ObjMaterials = Result<Vec<tobj::Material>, tobj::LoadError>;

/// An OBJ as tobj reads it, triangulated with one index per vertex: what both the mesh reader
/// and the visual reader start from.
fn load_obj(path: &Path) -> Result<(Vec<tobj::Model>, ObjMaterials), String> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    tobj::load_obj(path, &opts).map_err(|e| format!("not a readable OBJ: {e}"))
}

/// The positions the triangles use, renumbered in first-use order.
fn compact(positions: &[[f32; 3]], indices: impl Iterator<Item = u32>) -> crate::draw::MeshData {
    let mut map = vec![u32::MAX; positions.len()];
    let mut out = crate::draw::MeshData::default();
    for i in indices {
        let slot = &mut map[i as usize];
        if *slot == u32::MAX {
            *slot = out.positions.len() as u32;
            out.positions.push(positions[i as usize]);
        }
        out.indices.push(*slot);
    }
    out
}

/// The mesh, and where each piece's positions start in it.
fn read(path: &Path) -> Result<(crate::draw::MeshData, Vec<usize>), String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let mut out = crate::draw::MeshData::default();
    let mut starts = vec![0];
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
            let (models, _) = load_obj(path)?;
            starts.clear();
            let mut last_name: Option<&str> = None;
            for m in &models {
                let base = out.positions.len() as u32;
                // tobj starts a new model at every `o`/`g` line and at a material change;
                // only the former starts a new piece
                if last_name != Some(m.name.as_str()) {
                    starts.push(base as usize);
                    last_name = Some(m.name.as_str());
                }
                out.positions
                    .extend(m.mesh.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
                out.indices.extend(m.mesh.indices.iter().map(|i| i + base));
            }
            if starts.is_empty() {
                starts.push(0);
            }
        }
        other => {
            return Err(format!(
                "unsupported mesh format {other:?} (use .stl or .obj; .dae is read for robot links only)"
            ))
        }
    }
    Ok((out, starts))
}

#[cfg(test)]
mod tests {
    use super::*;

    const CUBE_FACES: &str = "f 1 2 3\nf 1 3 4\nf 5 6 7\nf 5 7 8\n";

    fn cube(x0: f64) -> String {
        let mut s = String::new();
        for z in [0.0, 1.0] {
            for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                s += &format!("v {} {y} {z}\n", x0 + x);
            }
        }
        s
    }

    fn write(name: &str, text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        (dir, p)
    }

    /// Two placed geometries: a unit triangle under a node that scales by 2 and then
    /// translates by (1, 0, 0) (document order: translate, then scale, so p -> 2p + x), and
    /// the same triangle under a row-major matrix that moves it by (0, 0, 5); the file is in
    /// millimetres (unit meter = 0.001).
    const DAE: &str = r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri"><mesh>
      <source id="tri-pos">
        <float_array id="tri-pos-array" count="9">0 0 0 1 0 0 0 1 0</float_array>
        <technique_common><accessor source="#tri-pos-array" count="3" stride="3"/></technique_common>
      </source>
      <vertices id="tri-vtx"><input semantic="POSITION" source="#tri-pos"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#tri-vtx" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="Scene">
      <node id="a"><translate>1 0 0</translate><scale>2 2 2</scale>
        <instance_geometry url="#tri"/></node>
      <node id="b"><matrix>1 0 0 0 0 1 0 0 0 0 1 5 0 0 0 1</matrix>
        <instance_geometry url="#tri"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>"##;

    #[test]
    fn collada_placed_geometries_are_pieces_in_metres() {
        let (_d, p) = write("tri.dae", DAE);
        let pieces = load_pieces(&p).unwrap();
        let close = |a: &[f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        assert_eq!(pieces.len(), 2);
        for (got, want) in
            pieces[0]
                .iter()
                .zip([[0.001, 0.0, 0.0], [0.003, 0.0, 0.0], [0.001, 0.002, 0.0]])
        {
            assert!(close(got, want), "{got:?} != {want:?}");
        }
        for (got, want) in
            pieces[1]
                .iter()
                .zip([[0.0, 0.0, 0.005], [0.001, 0.0, 0.005], [0.0, 0.001, 0.005]])
        {
            assert!(close(got, want), "{got:?} != {want:?}");
        }
        assert_eq!(load_points(&p).unwrap().len(), 6);
        // not for obstacles: no triangles are read
        assert!(load_triangles(&p).unwrap_err().contains("robot links only"));
        // Y_UP is refused rather than guessed
        let (_d2, y) = write("y.dae", &DAE.replace("Z_UP", "Y_UP"));
        assert!(load_pieces(&y).unwrap_err().contains("up_axis Y_UP"));
        let (_d3, bad) = write(
            "bad.dae",
            &DAE.replace("0 1 0</float_array>", "0 x 0</float_array>"),
        );
        assert!(load_pieces(&bad)
            .unwrap_err()
            .contains("not a finite number"));
    }

    #[test]
    fn obj_objects_and_groups_are_pieces() {
        // VHACD style: `o` per piece, global vertex numbers
        let faces2 = "f 9 10 11\nf 9 11 12\nf 13 14 15\nf 13 15 16\n";
        let text = format!(
            "o hull_0\n{}{CUBE_FACES}o hull_1\n{}{faces2}",
            cube(0.0),
            cube(3.0)
        );
        let (_d, p) = write("two.obj", &text);
        let pieces = load_pieces(&p).unwrap();
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0].len(), 8);
        assert_eq!(pieces[1].len(), 8);
        assert!(pieces[0].iter().all(|v| v[0] <= 1.0));
        assert!(pieces[1].iter().all(|v| v[0] >= 3.0));
        // `g` lines, vertices first, three groups
        let text = format!(
            "{}{}{}g a\n{CUBE_FACES}g b\n{faces2}g c\nf 17 18 19\n",
            cube(0.0),
            cube(3.0),
            "v 9 9 9\nv 9 9 10\nv 9 10 9\n"
        );
        let (_d, p) = write("groups.obj", &text);
        let pieces = load_pieces(&p).unwrap();
        assert_eq!(
            pieces.iter().map(Vec::len).collect::<Vec<_>>(),
            vec![8, 8, 3]
        );
        // all points together are what load_points gives
        assert_eq!(load_points(&p).unwrap().len(), 19);
    }

    #[test]
    fn plain_obj_and_material_runs_are_one_piece() {
        let (_d, p) = write("plain.obj", &format!("{}{CUBE_FACES}", cube(0.0)));
        let pieces = load_pieces(&p).unwrap();
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].len(), 8);
        // a material change inside one object does not cut it
        let text = format!(
            "mtllib m.mtl\no body\n{}usemtl red\nf 1 2 3\nf 1 3 4\nusemtl blue\nf 5 6 7\nf 5 7 8\n",
            cube(0.0)
        );
        let (d, p) = write("mtl.obj", &text);
        std::fs::write(
            d.path().join("m.mtl"),
            "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n",
        )
        .unwrap();
        let pieces = load_pieces(&p).unwrap();
        assert_eq!(pieces.len(), 1);
        assert_eq!(pieces[0].len(), 8);
    }
}
