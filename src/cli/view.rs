//! `tapom view` (the desktop app) and `tapom render` (an offscreen screenshot with the same
//! renderer), both behind the `viewer` feature.

use std::path::Path;
use tapom::Error;

/// What a build without the viewer says.
#[cfg(not(feature = "viewer"))]
const NO_VIEWER: &str =
    "this tapom was built without the `viewer` feature (build with default features)";

/// The bundled default scene `tapom view` opens without an argument.
pub const DEFAULT_SCENE: &str = "segment.toml";

/// Mesa's and Wayland's client libraries complain loudly ("XDG_RUNTIME_DIR is invalid or not
/// set") when there is no runtime folder, which reads like a failure though nothing fails;
/// give them a private one. Called before any thread or graphics instance exists.
fn ensure_runtime_dir() {
    #[cfg(unix)]
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        // one folder per user, reused by later runs
        let uid = std::fs::metadata("/proc/self")
            .map(|m| m.uid())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!("tapom-runtime-{uid}"));
        if std::fs::create_dir_all(&dir).is_ok()
            && std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok()
        {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}

pub fn view(scene: Option<&Path>) -> Result<i32, Error> {
    ensure_runtime_dir();
    let path = match scene {
        Some(p) => p.to_path_buf(),
        None => default_scene(),
    };
    #[cfg(feature = "viewer")]
    {
        let app = tapom::viewer::app::App::open(&path)?;
        tapom::viewer::window::run(app).map_err(|e| Error::Syntax {
            path: "<window>".into(),
            message: e,
        })?;
        Ok(0)
    }
    #[cfg(not(feature = "viewer"))]
    {
        let _ = path;
        Err(Error::Syntax {
            path: "<command line>".into(),
            message: NO_VIEWER.into(),
        })
    }
}

fn default_scene() -> std::path::PathBuf {
    let local = Path::new("scenes").join(DEFAULT_SCENE);
    if local.exists() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(DEFAULT_SCENE)
    }
}

pub struct RenderArgs<'a> {
    pub out: &'a Path,
    pub layers: &'a str,
    pub size: &'a str,
    pub camera: Option<&'a str>,
    pub seed: u64,
    pub at: f64,
    /// Segment every mesh obstacle without parts first (as `tapom segment` would, default
    /// settings) and draw the scene with the proposed parts.
    pub segment: bool,
}

fn parse_size(s: &str) -> Option<(u32, u32)> {
    let (w, h) = s.split_once(['x', 'X'])?;
    let (w, h) = (w.trim().parse().ok()?, h.trim().parse().ok()?);
    ((16..=8192).contains(&w) && (16..=8192).contains(&h)).then_some((w, h))
}

pub fn render(scene: &Path, a: &RenderArgs) -> Result<i32, Error> {
    ensure_runtime_dir();
    let cl = Path::new("<command line>");
    let layers = tapom::draw::Layers::parse(a.layers)
        .map_err(|r| Error::field(cl, "--layers", a.layers, r))?;
    let size = parse_size(a.size).ok_or_else(|| {
        Error::field(
            cl,
            "--size",
            a.size,
            "use WxH with 16..8192 pixels each, e.g. 1280x800",
        )
    })?;
    if !(0.0..=1.0).contains(&a.at) {
        return Err(Error::field(cl, "--at", a.at, "must be in 0..1"));
    }
    let loaded = tapom::Scene::load(scene)?;
    let s = if a.segment {
        let mut file = loaded.file.clone();
        let (obstacles, reports) = tapom::segment::scene::fill(
            &file.obstacles,
            scene,
            &tapom::segment::SegmentParams::default(),
            false,
            &mut tapom::events::NullObserver,
        )?;
        for r in &reports {
            eprintln!(
                "segmented {}: {} part(s) in {:.2} s",
                r.name,
                r.segmentation.parts().count(),
                r.segmentation.seconds
            );
        }
        file.obstacles = obstacles;
        tapom::Scene::from_file(scene, file)?
    } else {
        loaded.clone()
    };
    let camera = match a.camera {
        Some(c) => Some(
            tapom::draw::Camera::parse(c, tapom::draw::Camera::default())
                .map_err(|r| Error::field(cl, "--camera", c, r))?,
        ),
        None => None,
    };
    #[cfg(feature = "viewer")]
    {
        // segmented, the scene is framed as it was loaded, so the before and after pictures
        // share their camera
        let camera = camera.or_else(|| a.segment.then(|| tapom::viewer::app::framing(&loaded)));
        let spec = tapom::viewer::RenderSpec {
            layers,
            size,
            camera,
            seed: a.seed,
            at: a.at,
        };
        let (img, note) = tapom::viewer::render_scene(&s, &spec).map_err(|e| Error::Syntax {
            path: "<renderer>".into(),
            message: e,
        })?;
        if let Some(n) = note {
            eprintln!("note: {n}");
        }
        img.save(a.out).map_err(|e| {
            Error::io(
                a.out,
                "cannot write image",
                std::io::Error::other(e.to_string()),
            )
        })?;
        println!(
            "rendered {} ({}x{}) to {}",
            scene.display(),
            size.0,
            size.1,
            a.out.display()
        );
        Ok(0)
    }
    #[cfg(not(feature = "viewer"))]
    {
        let _ = (layers, size, camera, s, a.out, a.seed);
        Err(Error::Syntax {
            path: cl.into(),
            message: NO_VIEWER.into(),
        })
    }
}
