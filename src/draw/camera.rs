//! The orbit camera shared by the window and `tapom render`: a target point, yaw and pitch
//! around it, a distance. World z is up, as in the scene files.

use glam::{Mat4, Vec3};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub target: Vec3,
    /// Around world z, from +x (radians).
    pub yaw: f32,
    /// Above the xy plane (radians).
    pub pitch: f32,
    pub distance: f32,
    /// Vertical field of view (radians).
    pub fov_y: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            target: Vec3::new(0.3, 0.0, 0.4),
            // from behind and beside the robot, looking where it reaches
            yaw: -2.3,
            pitch: 0.5,
            distance: 2.6,
            fov_y: 45f32.to_radians(),
        }
    }
}

impl Camera {
    /// Frames a bounding box: the target at its centre, far enough to see all of it.
    pub fn framing(min: Vec3, max: Vec3) -> Camera {
        let c = Camera::default();
        let radius = ((max - min).length() * 0.5).max(0.2);
        Camera {
            target: (min + max) * 0.5,
            distance: radius / (c.fov_y * 0.5).sin() * 0.75,
            ..c
        }
    }

    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + Vec3::new(cp * cy, cp * sy, sp) * self.distance
    }

    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Z)
    }

    /// wgpu's clip space (depth 0..1).
    pub fn proj(&self, aspect: f32) -> Mat4 {
        let near = (self.distance * 0.01).max(1e-3);
        glam::camera::rh::proj::directx::perspective(
            self.fov_y,
            aspect.max(1e-3),
            near,
            self.distance * 20.0 + 10.0,
        )
    }

    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.proj(aspect) * self.view()
    }

    /// Drag to orbit: pixels to radians.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch + dy * 0.008).clamp(-1.55, 1.55);
    }

    /// Drag to pan in the view plane; `height` is the viewport height in pixels.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let view = self.view();
        let right = Vec3::new(view.x_axis.x, view.y_axis.x, view.z_axis.x);
        let up = Vec3::new(view.x_axis.y, view.y_axis.y, view.z_axis.y);
        let per_px = 2.0 * self.distance * (self.fov_y * 0.5).tan() / height.max(1.0);
        self.target += (-right * dx + up * dy) * per_px;
    }

    /// Scroll to zoom: positive `steps` move closer.
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * (-steps * 0.1).exp()).clamp(0.05, 100.0);
    }

    /// Pixel `(x, y)` (origin top left) of a `w x h` viewport to a world ray (origin, unit
    /// direction): what a click picks.
    pub fn ray(&self, x: f32, y: f32, w: f32, h: f32) -> (Vec3, Vec3) {
        let inv = self.view_proj(w / h).inverse();
        let ndc_x = 2.0 * x / w - 1.0;
        let ndc_y = 1.0 - 2.0 * y / h;
        let near = inv.project_point3(Vec3::new(ndc_x, ndc_y, 0.0));
        let far = inv.project_point3(Vec3::new(ndc_x, ndc_y, 1.0));
        (near, (far - near).normalize_or_zero())
    }

    /// World point to pixel (origin top left); `None` behind the camera.
    pub fn project(&self, p: Vec3, w: f32, h: f32) -> Option<glam::Vec2> {
        let clip = self.view_proj(w / h) * p.extend(1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(glam::Vec2::new(
            (ndc.x + 1.0) * 0.5 * w,
            (1.0 - ndc.y) * 0.5 * h,
        ))
    }

    /// `--camera yaw,pitch,distance[,tx,ty,tz]` (degrees and metres) for `tapom render`.
    pub fn parse(s: &str, fallback: Camera) -> Result<Camera, String> {
        let v: Vec<f32> = s
            .split(',')
            .map(|x| x.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("{s:?} is not a list of numbers"))?;
        if !(v.len() == 3 || v.len() == 6) || v.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "{s:?}: use yaw,pitch,distance or yaw,pitch,distance,x,y,z (degrees, metres)"
            ));
        }
        if v[2] <= 0.0 {
            return Err(format!("{s:?}: the distance must be > 0"));
        }
        let mut c = fallback;
        c.yaw = v[0].to_radians();
        c.pitch = v[1].to_radians().clamp(-1.55, 1.55);
        c.distance = v[2];
        if v.len() == 6 {
            c.target = Vec3::new(v[3], v[4], v[5]);
        }
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_pixel_looks_at_the_target() {
        let c = Camera::default();
        let (o, d) = c.ray(400.0, 300.0, 800.0, 600.0);
        // the ray through the centre passes the target
        let t = (c.target - o).dot(d);
        assert!((o + d * t - c.target).length() < 1e-4);
        let p = c.project(c.target, 800.0, 600.0).unwrap();
        assert!((p - glam::Vec2::new(400.0, 300.0)).length() < 1e-3);
    }

    #[test]
    fn project_inverts_ray() {
        let c = Camera::default();
        let p = Vec3::new(0.55, 0.1, 0.7);
        let px = c.project(p, 640.0, 480.0).unwrap();
        let (o, d) = c.ray(px.x, px.y, 640.0, 480.0);
        let t = (p - o).dot(d);
        assert!((o + d * t - p).length() < 1e-4);
    }

    #[test]
    fn parse_camera() {
        let c = Camera::parse("90,30,2,0,0,0.5", Camera::default()).unwrap();
        assert!((c.yaw - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert_eq!(c.target, Vec3::new(0.0, 0.0, 0.5));
        assert!(Camera::parse("1,2", Camera::default()).is_err());
        assert!(Camera::parse("1,2,-1", Camera::default()).is_err());
        assert!(Camera::parse("a,b,c", Camera::default()).is_err());
    }
}
